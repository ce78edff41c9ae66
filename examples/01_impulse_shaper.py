"""01_impulse_shaper: a ZVD impulse shaper for a 1 Hz mode with 5 % damping, a unit step through it (mirrored by 01_impulse_shaper.cpp).

The shaper comes from flexctl.shaping.zvd (Singer & Seering 1990); the C++ twin writes out the same closed form.
"""

import math

from flexctl import ImpulseShaper, shaping

design = shaping.zvd(wn=2 * math.pi, zeta=0.05)
shaper = ImpulseShaper(design, dt=1e-3)
print(f"taps={len(shaper.taps[0])} delay_samples={shaper.delay_samples}")
for i, (a, t) in enumerate(zip(design.amplitudes, design.times)):
    print(f"impulse={i} amplitude={a:.12g} time={t:.12g}")
for k in range(1501):
    y = shaper.step(1.0)
    if k % 250 == 0:
        print(f"k={k} y={y:.12g}")
