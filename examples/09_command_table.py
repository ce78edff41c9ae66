"""09_command_table: an offline-designed command replayed one row per sample (mirrored by 09_command_table.cpp).

A rest-to-rest move (a cosine position profile of 1 m in 1 s and its velocity, the nominal state x_ref a
StateFeedback tracks in Xu & Meckl's Fig. 8 loop) is played with end="hold": after its 11 rows the last row stays
(done). A triangular scan line of 8 rows is played with end="repeat": row k mod 8, forever.
"""

import math

import numpy as np

from flexctl import CommandTable

dt, T = 0.1, 11
s = np.arange(T) / (T - 1)  # normalised time of each row
move = np.column_stack([0.5 * (1.0 - np.cos(math.pi * s)), 0.5 * math.pi * np.sin(math.pi * s) / ((T - 1) * dt)])
table = CommandTable(move, dt=dt, end="hold")
print(f"rows={table.rows} width={table.width} duration={table.duration:.12g}")
for k in range(14):
    t, index = table.t, table.index
    x, v = table.step()
    print(f"k={k} index={index} t={t:.12g} x={x:.12g} v={v:.12g} done={int(table.done)}")

line = [j / 4.0 if j <= 4 else (8 - j) / 4.0 for j in range(8)]
scan = CommandTable(line, dt=1e-3, end="repeat")
for k in range(20):
    index = scan.index
    print(f"k={k} index={index} y={float(scan.step()[0]):.12g}")
