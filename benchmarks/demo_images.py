"""Run the demo on its embedded default and put its figures into docs/ (docs/demo.md, docs/images/).

    python benchmarks/demo_images.py
"""

from __future__ import annotations

import shutil
import tempfile
from pathlib import Path

from _report import ROOT, machine, today
from mocapdmp.services.demo import run_demo

IMAGES = ROOT / "docs" / "images"


def main() -> None:
    with tempfile.TemporaryDirectory() as tmp:
        out = Path(tmp) / "demo"
        report = run_demo(out)
        IMAGES.mkdir(parents=True, exist_ok=True)
        shown = []
        for png in sorted((out / "figures").glob("*.png")):
            name = f"demo-{png.stem}.png"
            shutil.copyfile(png, IMAGES / name)
            shown.append(name)
    lines = [
        "# What the demo shows",
        "",
        f"Written by `benchmarks/demo_images.py` from one run of `mocapdmp demo` on {today()}, {machine()}.",
        f"Data: {report.source}.",
        "",
        "| measured | value |",
        "| --- | --- |",
        *(f"| {k} | {v:.3f} |" for k, v in report.measured.items()),
        "",
    ]
    captions = {
        "demo-render.png": "The walk turning into a run (filmstrip of the stick-figure animation).",
        "demo-loss.png": "Loss components over training (the research's Figure 5.1).",
        "demo-rmse.png": "Per-channel rollout RMSE (Figure 5.2).",
        "demo-joints.png": "A channel of a demonstration against the model's rollout (Figure 5.43).",
        "demo-forcing.png": "Target force against the learned forcing term, per latent dimension (Figure 5.41).",
        "demo-latent.png": "The latent space, coloured by movement (Figures 3.12 and 3.13).",
        "demo-interpolation.png": "eta over time and the latent path of the walk-to-run transition (Figures 3.14, 5.77).",
        "demo-reconstruction.png": "The right knee missing in the second half: truth, reconstruction, error (Figures 5.51-5.58).",
    }
    for name in shown:
        lines += [f"## {captions.get(name, name)}", "", f"![{name}](images/{name})", ""]
    (ROOT / "docs" / "demo.md").write_text("\n".join(lines))
    print(f"wrote docs/demo.md and {len(shown)} images")


if __name__ == "__main__":
    main()
