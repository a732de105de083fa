"""Several robots in one world, stepped together and meeting shell to shell (pure).

A :class:`Fleet` holds one :class:`~ampsphere_sim.model.simulator.Simulator` per robot of a
world (``World.robots``: name, start, transmitter id), all with the same parameters, and
advances them with one call of ``kernel_multi.rk4_advance_many``: each RK4 stage first
computes the contact wrenches between the robots from that stage's states (shell on shell,
and fin on shell: the fins reach beyond the shell), then every robot's equations of motion,
so robots that meet push each other (docs/model.md, *Sphere-sphere contact*). Inputs,
outputs, resets and placements go through each robot's simulator (``fleet[name]``); time is
the fleet's. With one robot the numbers are exactly those of
``Simulator.step`` (the tests hold them equal bit for bit).

Only the compiled backend steps a fleet (the NumPy reference model takes the external wrench
as an input too, but has no multi-robot stepper).
"""

from dataclasses import dataclass
import math

from ampsphere_sim.model.kernel_multi import (
    CP_C,
    CP_K,
    CP_MU,
    CP_R,
    CP_REACH,
    CP_VC,
    N_CP,
    rk4_advance_many,
)
from ampsphere_sim.model.layout import E_INDEX, N_AUX, N_INPUT, N_STATE, S_ENERGY
from ampsphere_sim.model.params import default_params, ModelParams
from ampsphere_sim.model.simulator import _medium_world, Output, Simulator
from ampsphere_sim.world import Start, World
import numpy as np

E_ROBOTS = E_INDEX['work_robots']


def _positive(name: str, value: float, zero_ok: bool = False) -> float:
    value = float(value)
    if not math.isfinite(value) or value < 0.0 or (value == 0.0 and not zero_ok):
        raise ValueError('%s: must be %s, got %r' % (name, '>= 0' if zero_ok else '> 0', value))
    return value


@dataclass(frozen=True)
class ContactParams:
    """The sphere-sphere penalty contact between two shells (docs/model.md).

    Normal N = max(0, k delta + c v_n); regularised Coulomb friction mu N t / sqrt(|t|^2 +
    v_c^2). For two bodies of reduced mass m* = m_1 m_2 / (m_1 + m_2) the linear spring-damper
    has the damping ratio zeta = c / (2 sqrt(k m*)) and the coefficient of restitution
    e = exp(-pi zeta / sqrt(1 - zeta^2)) (:meth:`restitution`); the defaults give e = 0.50 for
    two whole robots (m* = 2.9 kg) and a contact lasting pi / sqrt(k / m*) = 17 ms.
    """

    stiffness: float = 1.0e5   # [N/m] k, as the shell-ground contact (delta = N / k)
    damping: float = 230.0     # [N s/m] c, e = 0.50 at m* = 2.9 kg
    friction: float = 0.5      # [-] mu, acrylic on acrylic (kinetic)
    creep: float = 0.05        # [m/s] v_c, the model's v_creep

    def __post_init__(self):
        """Check every value (ValueError naming it)."""
        _positive('stiffness', self.stiffness)
        _positive('damping', self.damping, zero_ok=True)
        _positive('friction', self.friction, zero_ok=True)
        _positive('creep', self.creep)

    def damping_ratio(self, reduced_mass: float) -> float:
        """Zeta = c / (2 sqrt(k m*)) [-] for a reduced mass m* [kg]."""
        return self.damping / (2.0 * math.sqrt(self.stiffness * reduced_mass))

    def restitution(self, reduced_mass: float) -> float:
        """E = exp(-pi zeta / sqrt(1 - zeta^2)) of the linear spring-damper (0 if overdamped)."""
        zeta = self.damping_ratio(reduced_mass)
        return math.exp(-math.pi * zeta / math.sqrt(1.0 - zeta * zeta)) if zeta < 1.0 else 0.0

    def pack(self, radius: float, fin_points=None) -> np.ndarray:
        """Return the kernel's ``cp`` vector (kernel_multi.CP_*).

        ``fin_points`` (P, 3) [m], shell frame: the reach of a robot is the farthest of them
        from its centre, or ``radius`` without fins.
        """
        cp = np.zeros(N_CP)
        cp[CP_K], cp[CP_C], cp[CP_MU], cp[CP_VC], cp[CP_R] = (
            self.stiffness, self.damping, self.friction, self.creep, radius)
        reach = radius
        if fin_points is not None and len(fin_points):
            reach = max(radius, float(np.max(np.linalg.norm(fin_points, axis=1))))
        cp[CP_REACH] = reach
        return cp


class Fleet:
    """Every robot of ``world`` (``World.robots``) simulated together.

    ``fleet[name]`` is that robot's Simulator (inputs: ``set_roll_voltage`` ...; its
    ``reset`` starts it at its own start). ``step(dt)`` advances all of them by dt [s] and
    returns their outputs in world order.
    """

    def __init__(self, world: World | None = None, params: ModelParams | None = None,
                 max_step: float = 1e-3, contact: ContactParams | None = None,
                 medium: str = 'water'):
        world = _medium_world(medium) if world is None else world
        self.params = default_params() if params is None else params
        self.contact = ContactParams() if contact is None else contact
        self.names = world.robot_names
        self.sims = [Simulator(self.params, max_step=max_step, world=world,
                               start=Start(r.x, r.y, r.yaw_deg)) for r in world.robots]
        self._index = {name: i for i, name in enumerate(self.names)}
        self._cp = self.contact.pack(self.params.radius, self.sims[0]._pts)
        self._cp_pts = self.sims[0]._pts
        n = len(self.sims)
        self._Y = np.zeros((n, N_STATE))
        self._U = np.zeros((n, N_INPUT))
        self._AUX = np.zeros((n, N_AUX))
        self._NF = np.zeros(n)
        self.t = 0.0

    def __len__(self) -> int:
        """Return the number of robots."""
        return len(self.sims)

    def __getitem__(self, name: str) -> Simulator:
        """Return the Simulator of the robot called ``name`` (KeyError if none)."""
        return self.sims[self._index[name]]

    @property
    def world(self) -> World:
        """The world all robots share."""
        return self.sims[0].world

    @property
    def max_step(self) -> float:
        """Longest RK4 substep [s]."""
        return self.sims[0].max_step

    def robot_contact_force(self, name: str) -> float:
        """Sum of the normal forces [N] other shells press on robot ``name`` (last step)."""
        return float(self._NF[self._index[name]])

    def reset(self, name: str | None = None, state: dict | None = None) -> None:
        """Put one robot (or, without a name, all and the clock) back at its start."""
        if name is None:
            for sim in self.sims:
                sim.reset(state)
            self.t = 0.0
            self._NF[:] = 0.0
            return
        sim = self[name]
        sim.reset(state)
        sim.t = self.t

    def set_world(self, world: World) -> None:
        """Move every robot into ``world`` at its present (x, y) (Simulator.set_world)."""
        for sim in self.sims:
            sim.set_world(world)

    def step(self, dt: float) -> list:
        """Advance every robot by dt [s] (RK4 substeps <= max_step); return their Outputs."""
        dt = float(dt)
        if not math.isfinite(dt):
            raise ValueError('dt: must be finite, got %r' % dt)
        steps = [sim._begin_step(dt) for sim in self.sims]
        n, h = steps[0]
        if n:
            for i, sim in enumerate(self.sims):
                self._Y[i] = sim._y
                self._U[i] = sim._u
            first = self.sims[0]
            if first._pts is not self._cp_pts:  # the fins changed (model parameters set live)
                self._cp = self.contact.pack(first.params.radius, first._pts)
                self._cp_pts = first._pts
            rk4_advance_many(self._Y, self.t, h, n, first._p, first._fins, first._pts,
                             self._U, first._wf, first._hf, self._AUX, self._cp, self._NF)
            self.t += dt
            for i, sim in enumerate(self.sims):
                sim._y[:] = self._Y[i]
                sim._aux[:] = self._AUX[i]
                sim.t = self.t
                sim._check_finite()
        return [sim.output() for sim in self.sims]

    def outputs(self) -> list:
        """Return the robots' current Outputs, in world order."""
        return [sim.output() for sim in self.sims]

    def work_by_robots(self, name: str) -> float:
        """Work [J] the other robots' shells did on robot ``name`` since its reset."""
        return float(self[name]._y[S_ENERGY + E_ROBOTS])


__all__ = ['ContactParams', 'Fleet', 'Output']
