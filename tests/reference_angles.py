"""The numeric reference for robots with continuous joints: one angle per joint, as the generated API takes.

Pinocchio's revolute-unbounded joint has nq = 2 (cos θ, sin θ) and nv = 1; this maps the angle
vector to that configuration before every numeric Pinocchio call and draws those angles over [−π, π].
"""

from __future__ import annotations

import numpy as np

from reference import Reference


class AngleReference(Reference):
    def __init__(self, urdf, tasks_yaml):
        super().__init__(urdf, tasks_yaml)
        m = self.model
        self.joints = [m.joints[j] for j in range(1, m.njoints)]
        self.continuous = np.array([j.nq == 2 for j in self.joints])

    def configuration(self, q):
        """Angles (nv) -> Pinocchio configuration (nq)."""
        out = np.zeros(self.model.nq)
        for j in self.joints:
            if j.nq == 2:
                out[j.idx_q], out[j.idx_q + 1] = np.cos(q[j.idx_v]), np.sin(q[j.idx_v])
            else:
                out[j.idx_q] = q[j.idx_v]
        return out

    def limits(self):
        lo, hi = self.model.lowerPositionLimit, self.model.upperPositionLimit
        lower = np.array([-np.pi if j.nq == 2 else lo[j.idx_q] for j in self.joints])
        upper = np.array([np.pi if j.nq == 2 else hi[j.idx_q] for j in self.joints])
        return lower, upper

    def dynamics(self, q, dq):
        return super().dynamics(self.configuration(q), dq)

    def tasks_full(self, q, dq):
        x, J, Jd, adq = super().tasks_full(self.configuration(q), dq)
        for t, s in zip(self.tasks, self.slices):
            if t["type"] == "joint":
                x[s] = [q[self.model.joints[self.model.getJointId(j)].idx_v] for j in t["joints"]]
        return x, J, Jd, adq

    def random_state(self, rng, sigma_min=0.05, max_pitch=1.25):
        lo, hi = self.limits()
        while True:
            q = rng.uniform(lo, hi)
            x, J, _, _ = self.tasks_full(q, np.zeros(self.n))
            if (np.linalg.svd(J, compute_uv=False)[-1] >= sigma_min
                    and all(abs(p) <= max_pitch for p in self.pitches(x))):
                return q, rng.normal(size=self.n)
