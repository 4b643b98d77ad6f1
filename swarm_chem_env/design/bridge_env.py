"""``swarm_chem_env/BridgeDesign-v0``: the bond constraints that make the swarm bridge its anchors.

The sibling of ``BondDesign-v0`` (:mod:`.env`) for the paper's application, a chain of robots
between two anchor robots (Sec. IV-C). The swarm is the Gazebo or the real-robot bridge preset
with the authors' physics; the target names it and the anchors' places (:mod:`.bridge`):

>>> import gymnasium as gym, swarm_chem_env
>>> env = gym.make("swarm_chem_env/BridgeDesign-v0", target="bridge:1.5")
>>> obs, info = env.reset(seed=0)
>>> obs, reward, terminated, truncated, info = env.step(env.action_space.sample())

===================  ============================================================================
Option               Meaning
===================  ============================================================================
``target``           ``"bridge:D"`` / ``"bridge-real:D"`` (anchors D metres apart, fixed),
                     ``"bridge:moves"`` / ``"bridge-real:moves"`` (the preset's anchor moves),
                     or a list of them on one preset: one is drawn per episode (goal-conditioned
                     over distances); ``reset(options={"target": T})`` picks one
``iterations``       simulated iterations per decision (default 20000: 200 s at dt = 0.01 s)
``decisions``        decisions per episode (default 1; > 1: the constraints change during the
                     run, from the state the previous ones left); ``"moves"`` (``*:moves``
                     targets): one decision at the start and one at each anchor move, each
                     running to the next move (the last to the run's end, 100 s after the last
                     move) — a per-move schedule; leave ``iterations`` unset then
``max_bond``         largest capacity and bound (default 4)
``reward``           ``"graded"`` (default) or ``"exact"`` (:func:`.bridge.score_checks` over the
                     decision's checks)
===================  ============================================================================

**Action** — as ``BondDesign-v0``: ``MultiDiscrete(action_nvec(3, max_bond))``, per species in
type order (O-like, C-like, anchor) ``[bound_i − 1, orbitals_i,0, orbitals_i,1, orbitals_i,2]``,
applied in canonical form (:mod:`.canonical`).

**Observation** — float32 ``Box(0, 1)``: the anchors' distance / the arena's free width (1), the
preset (one-hot, 2), anchors moved during the run (1), bound and orbitals in force / max_bond
(3 + 9; 0 before the first decision), connected now (1), reach now (1), the fraction of checks
connected so far (1), robots on the anchor-to-anchor path / robots (1), the fraction of robots
saturated (1), progress = decisions made / decisions (1).

**Reward** — after each decision: the decision's graded score (or exact: the fraction of its
checks with the anchors connected). ``info``: ``exact``, ``graded`` (this decision),
``run_exact``, ``run_graded`` (every check so far), ``first_connected_s``, ``connected_end``,
``chain_end``, ``census``, ``bound``/``orbitals`` (canonical, as applied), ``class_id``,
``iterations``, ``target``, ``decision``. The same seed gives the same episode, and a one-decision
episode the same scores as :func:`.swarm.run_episodes` of its setting and swarm seed.
"""

from __future__ import annotations

from typing import Any

import gymnasium as gym
import numpy as np
from gymnasium import spaces

from .._checks import check_int
from ..physics.constraints import Constraints
from .bridge import (
    CHECK,
    check_bridge,
    max_distance,
    probe_details,
    run_bridge,
    score_checks,
)
from .canonical import action_constraints, action_id, action_nvec, canonical
from .env import ConstraintActions, check_action
from .swarm import design_swarm
from .targets import BRIDGE_SYMBOLS, BridgeTarget, objective_class, parse_target
from .vector import SequentialDesignVectorEnv

__all__ = ["BridgeDesignEnv", "BridgeDesignVectorEnv", "BRIDGE_ITERATIONS"]

#: simulated iterations per decision: the paper's 200 s connection window
BRIDGE_ITERATIONS = 20000


def _bridge_targets(target) -> list[BridgeTarget]:
    targets = list(target) if isinstance(target, (list, tuple)) else [target]
    if not targets:
        raise ValueError("target: expected a bridge target or a non-empty list of them")
    out = []
    for t in targets:
        if objective_class(t) is not BridgeTarget:
            raise ValueError(f"target: BridgeDesign-v0 takes bridge targets ('bridge:1.5', "
                             f"'bridge-real:0.8', 'bridge:moves'), found {t!r}; fix: use "
                             f"BondDesign-v0 for molecules and shapes")
        out.append(parse_target(t, BRIDGE_SYMBOLS))
    if len({t.preset for t in out}) > 1:
        raise ValueError(f"target: expected bridge targets on one preset (one swarm), found "
                         f"{sorted({t.preset for t in out})}; fix: one env per preset")
    return out


def _move_windows(targets: list[BridgeTarget], iterations) -> list[int]:
    """``decisions="moves"``: the iterations from the start to the first anchor move, from
    each move to the next, and from the last to the end of the preset's run (the bridge
    report's windows, :func:`~swarm_chem_env.reproduce.bridge.bridge_events`)."""
    from ..reproduce.bridge import bridge_events, default_steps

    if iterations is not None:
        raise ValueError(f"iterations: with decisions='moves' each decision runs to the next "
                         f"anchor move (the last to the run's end); leave iterations unset, "
                         f"found {iterations!r}")
    fixed = [t.spec for t in targets if not t.moves]
    if fixed:
        raise ValueError(f"decisions='moves' needs targets whose anchors move ('bridge:moves', "
                         f"'bridge-real:moves'), found {fixed}; fix: give an integer decisions")
    cfg = design_swarm(targets[0])
    windows = [e.end - e.start for e in bridge_events(cfg, default_steps(cfg))]
    if len(windows) < 2 or min(windows) < CHECK:
        raise ValueError(f"decisions='moves': the preset {targets[0].preset!r} has no anchor "
                         f"move to decide at; fix: give an integer decisions")
    return windows


class BridgeDesignEnv(ConstraintActions, gym.Env):
    """Inverse design of bond constraints for a bridge (see the module docstring)."""

    metadata = {"render_modes": ["rgb_array"], "render_fps": 4}

    def __init__(self, target="bridge:1.0", *, iterations: int | None = None,
                 decisions: int | str = 1, max_bond: int = 4, reward: str = "graded",
                 early_stop: int | None = None, species=None, preset=None,
                 render_mode: str | None = None):
        self.targets = _bridge_targets(target)
        if early_stop is not None:
            raise ValueError("early_stop: a bridge episode runs every iteration (a bridge can "
                             "break and re-form); pass early_stop=None")
        if species is not None or preset is not None:
            raise ValueError("species/preset: a bridge target fixes its swarm (the bridge preset "
                             "its spec names); drop them")
        self._windows = None  # decisions="moves": the iterations of each decision
        if decisions == "moves":
            self._windows = _move_windows(self.targets, iterations)
            self.iterations = None  # per decision: decision_iterations(t)
            self.decisions = len(self._windows)
        else:
            self.iterations = check_int("iterations", BRIDGE_ITERATIONS if iterations is None
                                        else iterations, min=CHECK)
            if isinstance(decisions, str):
                raise ValueError(f"decisions: expected an integer >= 1 or 'moves', found "
                                 f"{decisions!r}")
            self.decisions = check_int("decisions", decisions, min=1)
        self.max_bond = check_int("max_bond", max_bond, min=2)
        if reward not in ("graded", "exact"):
            raise ValueError(f"reward: expected 'graded' or 'exact', found {reward!r}")
        self.reward_kind = reward
        if render_mode is not None and render_mode not in self.metadata["render_modes"]:
            raise ValueError(f"render_mode: expected None or 'rgb_array', found {render_mode!r}")
        self.render_mode = render_mode
        self._configs = {t.spec: design_swarm(t, max_bond=self.max_bond) for t in self.targets}
        self.config = self._configs[self.targets[0].spec]
        c = self.config
        self.symbols = c.symbols
        self.S = c.n_species
        self.N = c.n_robots
        self.counts = np.array([s.count for s in c.species], np.int64)
        self._width = max_distance(c)
        self.action_space = spaces.MultiDiscrete(action_nvec(self.S, self.max_bond))
        self._obs_size = 1 + 2 + 1 + self.S + self.S * self.S + 6
        self.observation_space = spaces.Box(0.0, 1.0, (self._obs_size,), np.float32)
        self._sims: dict[str, Any] = {}
        self.sim = None
        self.target = self.targets[0]
        self._applied = None
        self._probe = None
        self._t = 0

    # ---- the action mapping (as BondDesign-v0) -------------------------------------------
    def constraints_of(self, action, *, checked: bool = False) -> Constraints:
        """The canonical setting an action applies, as one :class:`~swarm_chem_env.Constraints`
        (``checked=True``: the action is already known to be in the action space)."""
        return canonical(action_constraints(action, self.S, self.max_bond, checked=checked),
                         self.counts)


    # ---- Gymnasium API --------------------------------------------------------------------
    def reset(self, *, seed: int | None = None, options: dict[str, Any] | None = None):
        from ..simulator import Simulator

        super().reset(seed=seed)
        opts = options or {}
        if "target" in opts:
            self.target = _bridge_targets(opts["target"])[0]
            if self.target.spec not in self._configs:
                if self.target.preset != self.targets[0].preset:
                    raise ValueError(f"reset(options={{'target': ...}}): expected a target on "
                                     f"the {self.targets[0].preset} preset, found "
                                     f"{self.target.spec!r}")
                self._configs[self.target.spec] = design_swarm(self.target,
                                                               max_bond=self.max_bond)
        elif len(self.targets) > 1:
            self.target = self.targets[int(self.np_random.integers(len(self.targets)))]
        else:
            self.target = self.targets[0]
        sim_seed = int(self.np_random.integers(0, 2**62))
        spec = self.target.spec
        if spec not in self._sims:
            self._sims[spec] = Simulator(self._configs[spec], seed=sim_seed)
        else:
            self._sims[spec].reset(sim_seed)
        self.sim = self._sims[spec]
        self._applied = None
        self._probe = None
        self._t = 0
        self._scores = (0.0, 0.0)
        return self._obs(), self._info(0)

    def step(self, action):
        if self.sim is None:
            raise RuntimeError("step(): call reset() first")
        if self._t >= self.decisions:
            raise RuntimeError("step(): the episode has ended (terminated); call reset()")
        a = check_action(self.action_space, action)
        c = self.constraints_of(a, checked=True)
        self.sim.set_constraints(c)
        self._applied = c
        self._applied_id = action_id(c, self.max_bond)
        before = 0 if self._probe is None else self._probe.connected.size
        its = self.decision_iterations(self._t)
        self._probe = run_bridge(self.sim, its, CHECK, self._probe)
        mine = type(self._probe)(self._probe.connected[before:], self._probe.reach[before:],
                                 self._probe.dt, CHECK, self._probe.chain_end)
        self._scores = score_checks(mine)
        self._t += 1
        exact, graded = self._scores
        reward = graded if self.reward_kind == "graded" else exact
        return self._obs(), float(reward), self._t >= self.decisions, False, \
            self._info(its)

    def decision_iterations(self, t: int) -> int:
        """Simulated iterations of decision ``t`` (0-based): ``iterations``, or with
        ``decisions="moves"`` the iterations to the next anchor move (the last: to the end)."""
        return self.iterations if self._windows is None else self._windows[t]

    def render(self):
        if self.render_mode != "rgb_array" or self.sim is None:
            return None
        from ..render import render_frame

        st = self.sim.state
        return render_frame(st.positions, st.species, st.bonds, st.bond_counts,
                            half_width=self.config.world.half_width, radii=self.config.radii,
                            species_names=self.config.species_names, bounded=st.bounded)

    # ---- helpers --------------------------------------------------------------------------
    def _obs(self) -> np.ndarray:
        S, mb, tgt = self.S, self.max_bond, self.target
        d = (0.0 if tgt.moves else tgt.distance / self._width)
        parts = [[d], [tgt.preset == "bridge", tgt.preset == "bridge-real"], [tgt.moves]]
        if self._applied is None:
            parts += [np.zeros(S), np.zeros(S * S)]
        else:
            parts += [self._applied.bound / mb, self._applied.orbitals.ravel() / mb]
        connected, reach = check_bridge(self.sim)
        p = self._probe
        frac = 0.0 if p is None else float(p.connected.mean())
        chain = 0 if p is None else p.chain_end
        parts += [[connected], [reach], [frac], [chain / self.N],
                  [self.sim.state.bounded.mean()], [self._t / self.decisions]]
        obs = np.concatenate([np.asarray(q, np.float64).ravel() for q in parts])
        return np.clip(obs, 0.0, 1.0).astype(np.float32)

    def _info(self, iterations: int) -> dict[str, Any]:
        exact, graded = self._scores
        info = {"exact": float(exact), "graded": float(graded), "census": self.sim.census(),
                "iterations": int(iterations), "target": self.target.spec,
                "decision": self._t}
        if self._probe is not None:
            run_exact, run_graded = score_checks(self._probe)
            info.update(run_exact=run_exact, run_graded=run_graded,
                        **probe_details(self._probe))
        if self._applied is not None:
            info.update(self._applied.to_dict(), class_id=self._applied_id)
        return info


class BridgeDesignVectorEnv(SequentialDesignVectorEnv):
    """``num_envs`` BridgeDesign-v0 envs stepped one after the other (a bridge swarm has anchors,
    which a :class:`~swarm_chem_env.SwarmBatch` does not batch), with the ``decide`` verb of
    :class:`~.vector.BondDesignVectorEnv` that the learners in ``train/`` use."""

    env_cls = BridgeDesignEnv
