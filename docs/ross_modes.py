"""Compare the free-free modes of configs/qiao2020_flexible.yaml's rotor in lobes and in ROSS.

The same shaft and disk built in ROSS (`lobes.amb.ross.to_ross`: ROSS's own Timoshenko
elements, at most 5 mm long) and solved by ROSS (`run_modal`), against lobes's FE model and
reduction, at rest and at 15000 rpm, forward and backward whirl apart. Needs the `ross` extra
(`pip install -e '.[ross]'`; its import takes about half a minute). Run:
python docs/ross_modes.py
"""

from __future__ import annotations

import numpy as np

from lobes.amb.flexible import reduce
from lobes.amb.ross import free_free_whirl, from_ross, ross_free_free_whirl, to_ross
from lobes.amb.shaft import Disk, Material, Section, build_shaft

HZ = 2 * np.pi
SECTIONS = [
    Section(-0.16, -0.05, 0.050, 0.042),
    Section(-0.05, 0.05, 0.090, 0.040),
    Section(0.05, 0.30, 0.050, 0.042),
]
DISKS = [Disk(-0.0072, 20.159, 0.1712, 0.3331)]
STEEL = Material(2.1e11, 7850.0, 0.3)
STATIONS = [-0.15, 0.15, 0.30]
SPIN_RPM = 15000.0


def main() -> None:
    own = reduce(build_shaft(STEEL, SECTIONS, DISKS, STATIONS), HZ * 5000, 0.0, STATIONS)
    built = to_ross(STEEL, SECTIONS, DISKS, STATIONS)
    via = from_ross(built, HZ * 5000, 0.0, STATIONS, offset=SECTIONS[0].start)
    head = ["mode", "rotor speed", "whirl", "lobes FE [Hz]", "ROSS [Hz]", "difference"]
    print("| " + " | ".join([*head, "ROSS via from_ross [Hz]"]) + " |")
    print("|---|---|---|---|---|---|---|")
    for spin_rpm in (0.0, SPIN_RPM):
        spin = spin_rpm * HZ / 60
        rows = []
        f_own, s_own = free_free_whirl(own, spin)
        f_ross, s_ross = ross_free_free_whirl(built, spin)
        f_via, s_via = free_free_whirl(via, spin)
        if spin == 0:  # each pair is one double root
            for k in range(4):
                rows.append(("—", f_own[2 * k], f_ross[2 * k], f_via[2 * k]))
        else:
            for sense, name in ((1, "forward"), (-1, "backward")):
                fo, fr, fv = (
                    f[s * sense > 0] for f, s in ((f_own, s_own), (f_ross, s_ross), (f_via, s_via))
                )
                skip = 1 if sense > 0 else 0  # the free-free nutation: forward, 0 at rest
                rows += [(name, fo[k], fr[k], fv[k]) for k in range(skip, skip + 4)]
        for k, (whirl, a, b, c) in enumerate(rows):
            mode = k % 4 + 1
            print(
                f"| {mode} | {spin_rpm:g} rpm | {whirl} | {a / HZ:.2f} | {b / HZ:.2f} | "
                f"{(a / b - 1) * 100:+.3f}% | {c / HZ:.2f} |"
            )


if __name__ == "__main__":
    main()
