"""A linear policy over a task's observation, saved as JSON, run by the env and by a node.

``action = clip(W obs + b, -1, 1)``: W is 2 x n (rows: roll stick, spin stick; columns: the
observation's entries by name), b the two biases. A file records the task and the
observation names, so a policy is never run on a vector whose entries mean something else.

The hand-tuned starting points follow the loops of docs/control.md, written as sticks:

* roll (speed): feed-forward ``kff v*`` plus ``kp (v* - v)``;
* spin (heading): the rotator is a reaction wheel (a positive stick turns psi negative), so
  the stick that holds the rotator at its momentum-neutral speed, about
  ``(0.4 / 24) (alpha_r_dot + 9.6 psi_dot)`` (back-EMF over the battery voltage), minus a yaw
  rate command ``kh sin(e) - kd psi_dot``.
"""

from dataclasses import dataclass
import json
import math
from typing import Mapping

from ampsphere_sim.envs.observation import LANDING_NAMES, TRACKING_NAMES
import numpy as np

TASK_NAMES = {'tracking': TRACKING_NAMES, 'landing': LANDING_NAMES}
#: (0.4 V s/rad back-EMF) / (24 V): the stick per rad/s of rotator speed (docs/control.md).
ROTATOR_STICK = 0.4 / 24.0
YAW_INERTIA_RATIO = 9.6  # [-] (yaw inertia of shell, IDU and rotator) / rotator inertia


class PolicyError(ValueError):
    """A policy file or mapping that cannot be used (one line: what and why)."""


@dataclass(frozen=True, eq=False)
class LinearPolicy:
    """``clip(weights @ obs + bias, -1, 1)`` for one task ('tracking' or 'landing')."""

    task: str
    weights: np.ndarray  # (2, n) [stick per unit of each observation entry]
    bias: np.ndarray  # (2,) [stick]

    def __post_init__(self):
        if self.task not in TASK_NAMES:
            raise PolicyError(f'task must be one of {sorted(TASK_NAMES)}, got {self.task!r}')
        n = len(TASK_NAMES[self.task])
        w = np.array(self.weights, dtype=float)
        b = np.array(self.bias, dtype=float)
        if w.shape != (2, n) or b.shape != (2,):
            raise PolicyError(f'{self.task}: weights must be 2 x {n} and bias 2, got '
                              f'{w.shape} and {b.shape}')
        if not (np.all(np.isfinite(w)) and np.all(np.isfinite(b))):
            raise PolicyError(f'{self.task}: weights and bias must be finite')
        w.setflags(write=False)
        b.setflags(write=False)
        object.__setattr__(self, 'weights', w)
        object.__setattr__(self, 'bias', b)

    @property
    def names(self) -> tuple:
        """The observation entries the columns stand for."""
        return TASK_NAMES[self.task]

    def __call__(self, obs) -> np.ndarray:
        """Return the sticks [roll, spin] (float32, in [-1, 1]) for one observation."""
        obs = np.asarray(obs, dtype=float)
        if obs.shape != (len(self.names),):
            raise ValueError(f'{self.task}: observation must have {len(self.names)} entries, '
                             f'got shape {obs.shape}')
        return np.clip(self.weights @ obs + self.bias, -1.0, 1.0).astype(np.float32)

    def to_dict(self) -> dict:
        """Return the JSON form: task, observation names, weights by name, bias."""
        return {'task': self.task, 'observation': list(self.names),
                'weights': {'roll': dict(zip(self.names, self.weights[0].tolist())),
                            'spin': dict(zip(self.names, self.weights[1].tolist()))},
                'bias': {'roll': float(self.bias[0]), 'spin': float(self.bias[1])}}

    @classmethod
    def from_dict(cls, data: Mapping) -> 'LinearPolicy':
        """Build from :meth:`to_dict`'s form; unknown or missing names are a PolicyError."""
        if not isinstance(data, Mapping):
            raise PolicyError('a policy must be a mapping (task, observation, weights, bias)')
        task = data.get('task')
        if task not in TASK_NAMES:
            raise PolicyError(f'task must be one of {sorted(TASK_NAMES)}, got {task!r}')
        names = TASK_NAMES[task]
        if list(data.get('observation', ())) != list(names):
            raise PolicyError(f"{task}: observation names differ from this version's "
                              f'{list(names)}')
        rows = []
        for stick in ('roll', 'spin'):
            row = (data.get('weights') or {}).get(stick)
            if not isinstance(row, Mapping) or set(row) - set(names):
                raise PolicyError(f'weights.{stick}: a mapping of observation names expected')
            rows.append([_number(f'weights.{stick}.{n}', row.get(n, 0.0)) for n in names])
        bias = data.get('bias') or {}
        if not isinstance(bias, Mapping):
            raise PolicyError('bias: a mapping {roll: ..., spin: ...} expected')
        return cls(task, np.array(rows), np.array([_number('bias.roll', bias.get('roll', 0.0)),
                                                   _number('bias.spin', bias.get('spin', 0.0))]))

    def save(self, path) -> None:
        """Write the policy as JSON to ``path``."""
        with open(path, 'w', encoding='utf-8') as f:
            json.dump(self.to_dict(), f, indent=2)
            f.write('\n')

    @classmethod
    def load(cls, path) -> 'LinearPolicy':
        """Read a policy written by :meth:`save`; a bad file is a PolicyError naming it."""
        try:
            with open(path, encoding='utf-8') as f:
                data = json.load(f)
        except OSError as exc:
            raise PolicyError(f'{path}: cannot read ({exc.strerror})') from None
        except json.JSONDecodeError as exc:
            raise PolicyError(f'{path}: not JSON ({exc.msg}, line {exc.lineno})') from None
        try:
            return cls.from_dict(data)
        except PolicyError as exc:
            raise PolicyError(f'{path}: {exc}') from None


def _number(name: str, value) -> float:
    if isinstance(value, bool) or not isinstance(value, (int, float)) \
            or not math.isfinite(value):
        raise PolicyError(f'{name}: a finite number expected, got {value!r}')
    return float(value)


def from_gains(task: str, gains: Mapping[str, float]) -> LinearPolicy:
    """Build a policy from named gains (see :data:`TRACKING_GAINS`, :data:`LANDING_GAINS`).

    Tracking: roll = kff v* + kp (v* - v); both tasks: spin = kr (alpha_r_dot + 9.6 psi_dot)
    - kh sin(e) + kd psi_dot; landing: roll = throttle (a bias) - kpitch theta.
    """
    names = TASK_NAMES[task]
    defaults = TRACKING_GAINS if task == 'tracking' else LANDING_GAINS
    unknown = set(gains) - set(defaults)
    if unknown:
        raise PolicyError(f'{task}: unknown gains {sorted(unknown)} (known: {sorted(defaults)})')
    g = dict(defaults, **{k: _number(k, v) for k, v in gains.items()})
    w = np.zeros((2, len(names)))
    b = np.zeros(2)
    col = {n: i for i, n in enumerate(names)}
    if task == 'tracking':
        w[0, col['speed_target']] = g['kff']
        w[0, col['speed_error']] = g['kp']
    else:
        b[0] = g['throttle']
        w[0, col['theta']] = -g['kpitch']
    w[1, col['alpha_r_dot']] = g['kr']
    w[1, col['psi_dot']] = g['kr'] * YAW_INERTIA_RATIO + g['kd']
    w[1, col['sin_heading_error']] = -g['kh']
    return LinearPolicy(task, w, b)


#: Hand-tuned gains of the tracking policy (sticks per m/s, per unit sin e, per rad/s).
TRACKING_GAINS = {'kff': 2.0, 'kp': 3.0, 'kh': 1.1, 'kd': 0.5, 'kr': ROTATOR_STICK}
#: Hand-tuned gains of the landing policy: full throttle, the heading held east.
LANDING_GAINS = {'throttle': 1.0, 'kpitch': 0.0, 'kh': 1.1, 'kd': 0.5, 'kr': ROTATOR_STICK}


def hand_tuned(task: str) -> LinearPolicy:
    """Return the hand-tuned policy of ``task`` ('tracking' or 'landing')."""
    if task not in TASK_NAMES:
        raise PolicyError(f'task must be one of {sorted(TASK_NAMES)}, got {task!r}')
    return from_gains(task, {})


def rollout(env, policy, seed=None, options=None, max_steps=None) -> dict:
    """Run one episode of ``env`` with ``policy``; return its return, steps and last info."""
    obs, info = env.reset(seed=seed, options=options)
    total, steps = 0.0, 0
    while max_steps is None or steps < max_steps:
        obs, reward, terminated, truncated, info = env.step(policy(obs))
        total += reward
        steps += 1
        if terminated or truncated:
            break
    return {'return': total, 'steps': steps, 'info': info}
