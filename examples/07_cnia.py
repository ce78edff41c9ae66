"""07_cnia: hysteresis compensation by continuous numerical inversion (CNIA, Xu & Meckl): for a desired output f_d,
find the input u whose Preisach output is f_d, and commit it; the model of 06_preisach, a desired triangle
between 0.05 and 0.4 (mirrored by 07_cnia.cpp)."""

import numpy as np

from flexctl import Cnia, Preisach

G = 17
everett = np.zeros((G, G))
for i in range(G):
    for j in range(i + 1):
        a, b = i / float(G - 1), j / float(G - 1)
        everett[i, j] = 0.5 * (a - b) * (a - b)
model = Preisach(everett, u_min=0.0, u_max=1.0, max_memory=32)
cnia = Cnia(model)  # rel_eps 0.002 of the output span, at most 60 evaluations
worst = 0.0
for k in range(401):
    phase = (k % 200) / 100.0  # 0..2
    f_d = 0.05 + 0.35 * (phase if phase < 1.0 else 2.0 - phase)
    u = cnia.step(f_d)
    worst = max(worst, abs(model.output - f_d))
    if k % 50 == 0:
        print(f"k={k} f_d={f_d:.12g} u={u:.12g} y={model.output:.12g} iterations={cnia.iterations}")
print(f"max_error={worst:.12g} tolerance={cnia.tolerance:.12g}")
