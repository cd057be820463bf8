#!/usr/bin/env python3
"""Reference values of the Lambert W function for tests/lambert_w.rs.

Made with mpmath (50 significant digits of working precision):
    python3 gen_reference.py > reference.csv
Each x is a double (written with repr, which round-trips exactly); W is the
exact W of that double, rounded to 25 significant digits.
"""
import random
from mpmath import mp, mpf, lambertw, e

mp.dps = 50
random.seed(20140513)
BP = float(-1 / e)  # double nearest -1/e, slightly below it

rows = []
def add(branch, x):
    w = lambertw(mpf(x), branch)
    rows.append((branch, x, mp.nstr(w.real, 25, strip_zeros=False)))

# principal branch: many decades, both signs of the exponent
for k in range(-300, 301, 7):
    for m in (1.0, 2.5, 7.3):
        add(0, m * 10.0 ** k)
for x in (1.0, 2.718281828459045, 0.5, 3.0, 10.0, 1e-4, 1.0001e-4, 9.999e-5, 0.25, -0.25, -0.2500001,
          1.7976931348623157e308, 5e-324, -1e-300, -1e-5, -1e-4, -0.1, -0.3, -0.36, -0.367):
    add(0, x)
# near the branch point: 1 + e x from 1e-17 to 0.3
for j in range(0, 400):
    c = 10.0 ** (-17 + 17 * j / 400)
    x = float((c - 1) / e)
    if x >= BP:
        add(0, x)
        add(-1, x)
# random points on [-1/e, 0) and [0, 20]
for _ in range(300):
    x = random.uniform(BP, 0.0)
    add(0, x)
    add(-1, x)
    add(0, random.uniform(0.0, 20.0))
# lower branch toward 0
for k in range(-320, 0, 3):
    add(-1, -(10.0 ** k))
for x in (-0.1, -0.25, -0.2500001, -0.2499999, -1e-2, -5e-324, BP):
    add(-1, x)

print("branch,x,w")
for b, x, w in rows:
    print(f"{b},{x!r},{w}")
