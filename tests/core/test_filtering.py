"""The resampler's Butterworth filter equals scipy.signal's design and zero-phase filtering."""

from __future__ import annotations

import numpy as np
import pytest
from scipy import signal

from mocapdmp.core.filtering import butter_lowpass, filtfilt


@pytest.mark.parametrize("order", [1, 2, 4, 6])
@pytest.mark.parametrize("cutoff", [0.05, 0.3, 0.5, 0.97])
def test_design_equals_scipy_butter(order, cutoff):
    b, a = butter_lowpass(order, cutoff)
    b_ref, a_ref = signal.butter(order, cutoff)
    np.testing.assert_allclose(a, a_ref, rtol=0, atol=1e-12 * np.abs(a_ref).max())
    np.testing.assert_allclose(b, b_ref, rtol=1e-10, atol=0)


@pytest.mark.parametrize("cutoff", [0.1, 0.5, 0.95])
@pytest.mark.parametrize(("frames", "padlen"), [(200, 60), (40, 39), (13, 12), (50, 0)])
def test_filtfilt_equals_scipy(cutoff, frames, padlen):
    rng = np.random.default_rng(0)
    t = np.arange(frames)[:, None, None]
    # a ramp, an offset and noise, over a (frames, 3, 2) block: the filter runs along axis 0 of any shape
    x = 0.3 * t + 5.0 + rng.normal(size=(frames, 3, 2))
    b, a = butter_lowpass(4, cutoff)
    ref = signal.filtfilt(*signal.butter(4, cutoff), x, axis=0, padtype="odd", padlen=padlen)
    out = filtfilt(b, a, x, padlen)
    assert out.shape == x.shape
    np.testing.assert_allclose(out, ref, rtol=1e-10, atol=1e-10 * np.abs(ref).max())


def test_refuses_a_cutoff_outside_nyquist_and_a_pad_longer_than_the_signal():
    with pytest.raises(ValueError, match="cut-off"):
        butter_lowpass(4, 1.0)
    with pytest.raises(ValueError, match="padlen"):
        filtfilt(*butter_lowpass(4, 0.5), np.zeros((10, 2)), 10)


def test_downsampling_does_not_import_scipy_signal():
    """The reason this module exists: resampling (every training on demonstrations of different lengths) starts fast."""
    import subprocess
    import sys

    probe = (
        "import sys\nimport numpy as np\nfrom mocapdmp.core.motion import resample_values\n"
        "out = resample_values(np.cumsum(np.ones((100, 3)), axis=0), 70)\n"
        "assert out.shape == (70, 3)\nprint('scipy.signal' in sys.modules)"
    )
    proc = subprocess.run([sys.executable, "-c", probe], capture_output=True, text=True)
    assert proc.returncode == 0, proc.stderr
    assert proc.stdout.split() == ["False"]
