"""A Python plant for the tests that drive C++ loops: the regulator is an exact first-order lag
(so every sample can be checked analytically) and length and fiber are static maps of pressure
and load that each test chooses."""
import math

import pamctl


class LagPlant(pamctl.Plant):
    """Pressure follows the command through a first-order lag of `tau_s`; `length_mm(p, load)`
    and `fiber(p)` give the other columns. Records every step as (command_kpa, dt_s, p)."""

    def __init__(self, tau_s, load_n, length_mm, fiber):
        super().__init__()
        self.tau_s = tau_s
        self.load_n = load_n
        self._length_mm = length_mm
        self._fiber = fiber
        self.reset(0)

    def reset(self, seed):
        self.t, self.p = 0.0, 0.0
        self.seed = seed
        self.steps = []

    def step(self, command_kpa, dt_s):
        a = math.exp(-dt_s / self.tau_s)
        self.p = a * self.p + (1.0 - a) * command_kpa
        self.t += dt_s
        self.steps.append((command_kpa, dt_s, self.p))
        return pamctl.Sample(time_s=self.t, pressure_kpa=self.p, fiber=self._fiber(self.p),
                             load_n=self.load_n, length_mm=self._length_mm(self.p, self.load_n),
                             command_kpa=command_kpa)

    def set_load(self, load_n):
        self.load_n = load_n

    def set_load_profile(self, profile):
        self.load_n = profile.at(self.t)

    def time_s(self):
        return self.t
