"""Library services: what each CLI command does, callable from Python.

Domain objects in and out; services never print and never exit. Long
operations report progress through a callback.
"""

from .dataset import ExportResult, ImportResult, dataset_info, export_amc, import_amc

__all__ = ["ExportResult", "ImportResult", "dataset_info", "export_amc", "import_amc"]
