#!/usr/bin/env python3
"""Reference fixture for the RLS estimator, made with an independent
implementation: padasip 1.2.2's FilterRLS (mu = forgetting factor,
initial matrix R = I / eps).

    pip install padasip==1.2.2 numpy
    python3 tools/make_rls_fixture.py > plugins/estimators/tests/fixtures/padasip_rls.csv

Columns: phi0, phi1, y (inputs), e (a-priori error), w0, w1 (weights after
the update). The regressor mimics planar friction (B.2): phi = [a, sign(v) F_n]
with the parameters changing half way, so that forgetting matters.
"""
import numpy as np
import padasip as pa

rng = np.random.default_rng(20231)
n = 3000
a = rng.normal(0.0, 1.0, n)
fn = rng.uniform(1.0, 5.0, n) * np.where(rng.uniform(size=n) < 0.5, -1.0, 1.0)
x = np.stack([a, fn], axis=1)
theta = np.where(np.arange(n)[:, None] < n // 2, [0.35, 0.23], [0.50, 0.40])
y = np.sum(x * theta, axis=1) + rng.normal(0.0, 0.01, n)

f = pa.filters.FilterRLS(n=2, mu=0.999, eps=1e-3, w="zeros")
print("phi0,phi1,y,e,w0,w1")
for k in range(n):
    yk = f.predict(x[k])
    e = y[k] - yk
    f.w += f.learning_rule(e, x[k])
    print(",".join(repr(float(v)) for v in (x[k, 0], x[k, 1], y[k], e, f.w[0], f.w[1])))
