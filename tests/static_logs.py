"""Static multi-position logs written as the logger writes them, without the harness: counts of an
ideal ADXL335 at 3 V on a 10-bit ADC with a 5 V reference (zero g at 1.5 V = 307.2 counts,
0.3 V/g = 61.44 counts/g), with a little dither; an axis may be replaced by a constant (dead)."""
from __future__ import annotations

ZERO_G, PER_G = 306.7, 61.44  # counts: 1.5 V and 0.3 V/g at 5 V / 2^10, minus the half count
POSITIONS = {"x-up": (1, 0, 0), "x-down": (-1, 0, 0), "y-up": (0, 1, 0), "y-down": (0, -1, 0),
             "z-up": (0, 0, 1), "z-down": (0, 0, -1)}


def write_log(path, dead: dict, device: str = "ADXL335", repeats: int = 2, rows: int = 12, shift=None):
    """Every position `repeats` times; `dead`: axis -> the count it reads whatever the position;
    `shift`: (repeat, position) -> counts added to every axis of that placement (a moved board)."""
    lines = [f"# device: {device}", "# adc_bits: 10", "# vref: 5.0", "# supply: 3.0", "t_s,x,y,z,orientation"]
    t = 0.0
    for rep in range(repeats):
        for name, u in POSITIONS.items():
            extra = (shift or {}).get((rep, name), 0)
            for i in range(rows):
                c = [int(ZERO_G + PER_G * u[k] + (i % 3) * 0.5) + extra for k in range(3)]
                for axis, value in dead.items():
                    c["xyz".index(axis)] = value
                lines.append(f"{t:.2f},{c[0]},{c[1]},{c[2]},{name}")
                t += 0.01
    path.write_text("\n".join(lines) + "\n", encoding="utf-8")
    return path
