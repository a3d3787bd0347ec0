"""Figures: functions that draw on matplotlib Axes; matplotlib is imported lazily."""
