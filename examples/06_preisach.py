"""06_preisach: the classical Preisach operator (Xu & Meckl, eq. 2) with a uniform density, Everett function
E(a, b) = (a - b)^2 / 2 on a 17 x 17 grid over [0, 1], driven by a decaying triangle: the output traces nested
hysteresis loops (mirrored by 06_preisach.cpp)."""

import numpy as np

from flexctl import Preisach

G = 17
everett = np.zeros((G, G))
for i in range(G):
    for j in range(i + 1):
        a, b = i / float(G - 1), j / float(G - 1)
        everett[i, j] = 0.5 * (a - b) * (a - b)
model = Preisach(everett, u_min=0.0, u_max=1.0, max_memory=32)
u = 0.0
for p in (1.0, 0.2, 0.8, 0.4, 0.6, 0.0):
    for n in range(50):
        u = u + (p - u) / float(50 - n)
        model.step(u)
    print(f"u={u:.12g} y={model.output:.12g} memory={len(model.memory)}")
