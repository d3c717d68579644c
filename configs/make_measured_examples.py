"""Write the bundled measured-FRF examples from known modes, one tool point in every format.

The tool point is that of two_direction_modes.yaml with its principal axes turned by 5° (so
the cross terms xy = yx are present), noise-free, 200–3200 Hz in 2 Hz steps:

    measured/tool.csv            CSV, full precision (the README's columns)
    measured/tool.uff            UFF 58, ASCII, single precision (E13.5: 6 digits)
    measured/tool_58b.uff        UFF 58b, binary, double precision, uneven abscissa
    measured/tool_accel.uff      UFF 58b accelerance [(m/s^2)/N], the hammer-test quantity
    measured/tool_{xx,yy,xy,yx}.frf   CutPro .frf text, one term each
    measured/tap_{0,15000,30000}rpm.uff  UFF 58b tap tests at three spindle speeds of a tool
                                 point whose modes soften with speed (4% at 30000 rpm)

Run from the repository root: ``python configs/make_measured_examples.py``. The configs
measured_*.yaml use these files. Needs pyuff.
"""

from __future__ import annotations

import sys
import warnings
from pathlib import Path

import numpy as np

OUT = Path(__file__).resolve().parent / "measured"
MODES_X = ((610.0, 0.035, 3.2e7), (1420.0, 0.018, 1.1e7))  # (f_n [Hz], ζ [-], k [N/m])
MODES_Y = ((650.0, 0.030, 3.6e7), (1510.0, 0.020, 1.3e7))
TILT_DEG = 5.0
DIRS = {"xx": (1, 1), "yy": (2, 2), "xy": (1, 2), "yx": (2, 1)}  # UFF (response, reference)
INDEX = {"xx": (0, 0), "yy": (1, 1), "xy": (0, 1), "yx": (1, 0)}


def tool_frf(f_hz: np.ndarray) -> np.ndarray:
    """Receptance [m/N] at ``f_hz``, shape (n, 2, 2), milling frame."""
    w = 2 * np.pi * f_hz

    def modes(ms: tuple[tuple[float, float, float], ...]) -> np.ndarray:
        return sum(1 / (k * (1 - (w / (2 * np.pi * fn)) ** 2 + 2j * z * w / (2 * np.pi * fn)))
                   for fn, z, k in ms)  # fmt: skip

    g = np.zeros((f_hz.size, 2, 2), dtype=complex)
    g[:, 0, 0], g[:, 1, 1] = modes(MODES_X), modes(MODES_Y)
    t = np.deg2rad(TILT_DEG)
    rot = np.array([[np.cos(t), -np.sin(t)], [np.sin(t), np.cos(t)]])
    return rot @ g @ rot.T


def tool_frf_at_speed(f_hz: np.ndarray, rpm: float) -> np.ndarray:
    """The tool point with every mode softened by ``1 − 0.04 (rpm/30000)²`` in frequency at
    constant modal mass (bearing softening with speed), no tilt, shape (n, 2, 2) [m/N]."""
    w = 2 * np.pi * f_hz
    soft = 1 - 0.04 * (rpm / 30000) ** 2
    g = np.zeros((f_hz.size, 2, 2), dtype=complex)
    for axis, modes in enumerate((MODES_X, MODES_Y)):
        for fn, z, k in modes:
            r = w / (2 * np.pi * fn * soft)
            g[:, axis, axis] += 1 / (k * soft**2 * (1 - r**2 + 2j * z * r))
    return g


def write_csv(path: Path, f_hz: np.ndarray, g: np.ndarray) -> None:
    cols = ["frequency_hz", "xx_re", "xx_im", "yy_re", "yy_im", "xy_re", "xy_im", "yx_re", "yx_im"]
    with path.open("w") as fh:
        fh.write(",".join(cols) + "\n")
        for i in range(f_hz.size):
            vals = [f_hz[i]]
            for term in ("xx", "yy", "xy", "yx"):
                v = g[i][INDEX[term]]
                vals += [v.real, v.imag]
            fh.write(",".join(repr(float(v)) for v in vals) + "\n")


def write_frf(path: Path, f_hz: np.ndarray, h: np.ndarray) -> None:
    """The layout of leekunhwee/Dynamics' Matlab2CutPro.m: the first data row, then the
    labels, on line 1; then one tab-separated row per frequency."""
    with path.open("w") as fh:
        fh.write(f"{f_hz[0]:14.6e}\t{h[0].real:14.12e}\t{h[0].imag:14.12e}\t")
        fh.write("Freq\tHz\tReal\tm/N\tImag\tReal\t\n")
        for i in range(1, f_hz.size):
            fh.write(f"{f_hz[i]:14.6e}\t{h[i].real:14.12e}\t{h[i].imag:14.12e}\t\n")


def write_uff(
    path: Path, f_hz: np.ndarray, g: np.ndarray, binary: bool, accelerance: bool = False
) -> None:
    import pyuff

    path.unlink(missing_ok=True)  # pyuff's 'overwrite' truncates binary records: append
    uff = pyuff.UFF(str(path))
    w = 2 * np.pi * f_hz
    for term, (rsp, ref) in DIRS.items():
        h = g[(slice(None), *INDEX[term])]
        if accelerance:
            h = -(w**2) * h
        dset = pyuff.prepare_58(
            binary=int(binary),
            id1=f"tool point {term}",
            func_type=4,
            rsp_node=1,
            rsp_dir=rsp,
            ref_node=1,
            ref_dir=ref,
            rsp_ent_name="tool",
            ref_ent_name="tool",
            abscissa_spacing=0 if binary else 1,
            abscissa_spec_data_type=18,
            abscissa_axis_units_lab="Hz",
            ordinate_spec_data_type=12 if accelerance else 8,
            ordinate_axis_units_lab="m/s^2" if accelerance else "m",
            orddenom_spec_data_type=13,
            orddenom_axis_units_lab="N",
            x=f_hz,
            data=h,
        )
        if not binary:
            dset["ord_data_type"] = 5  # complex single precision: E13.5 fields
        with warnings.catch_warnings():
            # pyuff's binary writer drops an open handle (2.5.8): its warning, not ours.
            warnings.simplefilter("ignore", ResourceWarning)
            uff.write_sets(dset, mode="add", force_double=binary)


def main() -> int:
    OUT.mkdir(exist_ok=True)
    f_hz = np.arange(200.0, 3200.0 + 1e-9, 2.0)
    g = tool_frf(f_hz)
    write_csv(OUT / "tool.csv", f_hz, g)
    write_uff(OUT / "tool.uff", f_hz, g, binary=False)
    write_uff(OUT / "tool_58b.uff", f_hz, g, binary=True)
    write_uff(OUT / "tool_accel.uff", f_hz, g, binary=True, accelerance=True)
    for term, (i, j) in INDEX.items():
        write_frf(OUT / f"tool_{term}.frf", f_hz, g[:, i, j])
    f_tap = np.arange(200.0, 3200.0 + 1e-9, 4.0)
    for rpm in (0, 15000, 30000):
        write_uff(OUT / f"tap_{rpm}rpm.uff", f_tap, tool_frf_at_speed(f_tap, rpm), binary=True)
    print(f"wrote the measured examples to {OUT}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
