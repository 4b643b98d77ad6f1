"""The risk-seeking policy-gradient designer (:mod:`swarm_chem_env.design.learners.rspg`, the
library of ``train/rspg_bond_design.py``), in-process."""

from __future__ import annotations

import contextlib
import copy
import csv
import io
import json

import numpy as np
import pytest

torch = pytest.importorskip("torch", reason="torch (the rl extra) is not installed")

from swarm_chem_env.design.learners import rspg  # noqa: E402
from swarm_chem_env.design.tally import ranked_keys  # noqa: E402

SMALL = ["--target", "H2O", "--species", "hydrogen=8,oxygen=4", "--iterations", "80"]


def _run(tmp_path, *extra) -> dict:
    buf = io.StringIO()
    with contextlib.redirect_stdout(buf):
        s = rspg.main([*SMALL, "--out", str(tmp_path), *extra])
    last = json.loads(buf.getvalue().strip().splitlines()[-1])
    assert last == json.loads(json.dumps(s))
    return s


def test_same_command_same_run_and_every_episode_charged(tmp_path):
    a = _run(tmp_path / "a", "--budget", "32", "--batch", "8", "--checkpoints", "16")
    b = _run(tmp_path / "b", "--budget", "32", "--batch", "8", "--checkpoints", "16")
    for s in (a, b):
        s.pop("wall_time_s")
    assert a == b
    assert a["episodes"] == 32 and a["iterations"] == 32 * 80
    rows = list(csv.DictReader(open(tmp_path / "a" / "progress.csv")))
    assert [int(r["episodes"]) for r in rows] == [8, 16, 24, 32]
    assert int(rows[-1]["iterations"]) == a["iterations"]
    # the proposal after 16 episodes is the best of the first two generations: never better
    # than the final one, which saw those episodes too (best-so-far is monotone in training)
    early = a["checkpoints"]["16"]["H2O"]
    assert float(rows[1]["best_graded"]) == pytest.approx(early["graded"])
    assert a["proposal"]["graded"] >= early["graded"] - 1e-12
    assert (tmp_path / "a" / "policy.pt").stat().st_size > 0


def test_proposal_is_the_best_mean_over_the_classes_it_sampled():
    args = rspg.Args(target="H2O", species="hydrogen=8,oxygen=4", iterations=60, batch=8)
    learner = rspg.Learner(args, rspg.env_kwargs(args))
    for g in range(3):
        learner.generation(g)
    assert learner.episodes == 24
    assert sum(c[0] for c in learner.classes.values()) == 24
    prop = learner.proposals()["H2O"]
    means = [c[1] / c[0] for c in learner.classes.values()]
    assert prop["graded"] == pytest.approx(max(means))
    n, sg, _, b, o = learner.classes[("H2O", prop["class_id"])]
    assert (prop["bound"], prop["orbitals"], prop["episodes"]) == (b, o, n)


def test_update_reinforces_the_top_quantile_and_nothing_on_a_flat_batch():
    args = rspg.Args(target="H2O", species="hydrogen=8,oxygen=4", iterations=60, batch=8,
                     ent_coef=0.0, ent_final=0.0, risk=0.25)
    learner = rspg.Learner(args, rspg.env_kwargs(args))
    obs, acts = learner.sample(0)
    targets = ["H2O"] * 8
    with torch.no_grad():
        before, _ = learner.policy.logp_entropy(obs, acts)
    learner.update(obs, acts, torch.zeros(8), targets)  # no episode above the others
    with torch.no_grad():
        flat, _ = learner.policy.logp_entropy(obs, acts)
    assert torch.equal(flat, before)
    rewards = torch.tensor([0.1, 0.2, 0.9, 0.0, 0.3, 0.1, 0.2, 0.0])
    learner.update(obs, acts, rewards, targets)
    with torch.no_grad():
        after, _ = learner.policy.logp_entropy(obs, acts)
    assert after[2] > before[2]  # the best episode became more likely
    assert after[2] - before[2] == (after - before).max()


@pytest.mark.parametrize("argv, needle", [
    (["--risk", "0"], "--risk: expected a quantile in (0, 1]"),
    (["--checkpoints", "x"], "--checkpoints: expected comma-separated integers"),
    (["--batch", "1"], "--batch"),
    (["--decide-at-moves", "--decisions", "2"], "--decide-at-moves sets the decisions"),
])
def test_bad_arguments_one_clear_line(tmp_path, capsys, argv, needle):
    with pytest.raises(SystemExit):
        rspg.main([*SMALL, "--out", str(tmp_path), *argv])
    err = capsys.readouterr().err
    assert needle in err


def _flat_policy(S=2, mb=4):
    return rspg.Policy(3, S, mb, 0, "flat", torch)


def test_class_sets_follow_the_canonical_rules():
    pol = _flat_policy()
    # H: bound 1, caps H 2, O 3; O: bound 2, caps H 4, O 0; and a row whose bound 4 exceeds
    # its usable capacity: H: bound 4, caps H 0, O 1 (O -> H 1)
    z = torch.tensor([[0, 2, 3, 1, 4, 0], [3, 0, 1, 1, 1, 0]])
    sets = [m.numpy() for m in pol.class_sets(z)]
    hb, hh, ho, ob, oh, oo = sets
    assert hb[0].tolist() == [True, False, False, False]  # bound 1 <= usable 2: itself
    assert hh[0].tolist() == [False, True, True, True, True]  # at/above bound 1
    assert ho[0].tolist() == [False, True, True, True, True]
    assert ob[0].tolist() == [False, True, False, False]  # bound 2 = usable 2: itself
    assert oh[0].tolist() == [False, False, True, True, True]  # 4 >= bound 2
    assert oo[0].all()  # O -> O: no capacity back, inert
    assert hh[1].all()  # H -> H 0 in both directions: inert
    assert hb[1].tolist() == [False, True, True, True]  # bound 4 > usable 1 + 1: 2..4
    assert ho[1].tolist() == [False, True, False, False, False]  # 1 < bound 4: itself


def test_class_credit_gives_equivalent_settings_one_probability():
    pol = _flat_policy()
    torch.nn.init.normal_(pol.net[-1].weight, generator=torch.Generator().manual_seed(0))
    obs = torch.rand((2, 3), generator=torch.Generator().manual_seed(1))
    obs[1] = obs[0]
    # H:1[H2 O3] O:2[H4 O0] and H:1[H4 O1] O:2[H2 O0]: one canonical class
    z = torch.tensor([[0, 2, 3, 1, 4, 0], [0, 4, 1, 1, 2, 0]])
    from swarm_chem_env.design.canonical import class_id, decode_action

    assert len({class_id(*decode_action(a, 2), 4) for a in z.numpy()}) == 1
    lp, _ = pol.logp_entropy(obs, z, "class")
    assert lp[0].item() == pytest.approx(lp[1].item())
    raw, _ = pol.logp_entropy(obs, z, "raw")
    assert raw[0].item() != pytest.approx(raw[1].item())
    assert (lp >= raw - 1e-6).all()  # a set holds the value drawn


def test_explore_draws_part_of_each_batch_uniformly(tmp_path):
    s = _run(tmp_path, "--budget", "16", "--batch", "8", "--explore", "0.5")
    assert s["episodes"] == 16


@pytest.mark.parametrize("extra", [["--policy", "paired"], ["--decisions", "2"], ["--relabel"],
                                   ["--inputs", "open"]])
def test_independent_learners_refuse_the_single_agent_options(tmp_path, capsys, extra):
    from swarm_chem_env.design.learners import per_species as marl_bond_design

    with pytest.raises(SystemExit):
        marl_bond_design.main([*SMALL, "--out", str(tmp_path), *extra])
    assert "--explore, --decisions, --relabel and --inputs belong to" in capsys.readouterr().err


def test_saved_policy_loads_back_and_its_mode_is_the_argmax(tmp_path):
    _run(tmp_path, "--budget", "16", "--batch", "8", "--hidden", "8")
    args = rspg.Args(target="H2O", species="hydrogen=8,oxygen=4", iterations=80)
    learner = rspg.Learner(args, rspg.env_kwargs(args))
    obs, _ = learner.env.reset(seed=[3] * args.batch)
    o = torch.as_tensor(obs)
    pol = rspg.load_policy(tmp_path / "policy.pt", o.shape[1], 2, 4)
    saved = torch.load(tmp_path / "policy.pt", weights_only=False)["state_dict"]
    for k, v in pol.net.state_dict().items():
        assert torch.equal(v, saved[k])
    mode = pol.mode(o)
    logits = torch.split(pol.net(o), pol.sizes, dim=1)
    assert mode.shape == (args.batch, len(pol.sizes))
    for j, lg in enumerate(logits):
        assert torch.equal(mode[:, j], lg.argmax(1))
        assert torch.all(lg.gather(1, mode[:, j:j + 1]) >= lg.max(1, keepdim=True).values)
    acts = pol.actions(mode)
    assert all(learner.env.single_action_space.contains(a) for a in acts)


def test_schedules_charge_every_decision_and_propose_the_best_schedule(tmp_path):
    # two decisions of 40 iterations: every episode costs 80, the tally is per schedule
    s = _run(tmp_path, "--budget", "16", "--batch", "8", "--decisions", "2", "--iterations",
             "40", "--reward", "exact")
    assert s["episodes"] == 16 and s["iterations"] == 16 * 80
    prop = s["proposal"]
    assert len(prop["schedule"]) == 2 and len(prop["class_id"]) == 2
    for step, cid in zip(prop["schedule"], prop["class_id"], strict=True):
        assert step["class_id"] == cid and len(step["bound"]) == 2
    args = rspg.Args(target="H2O", species="hydrogen=8,oxygen=4", iterations=40, batch=8,
                     decisions=2, reward="exact")
    learner = rspg.Learner(args, rspg.env_kwargs(args))
    learner.generation(0)
    assert learner.episodes == 8 and learner.iterations == 8 * 80
    assert sum(c[0] for c in learner.classes.values()) == 8
    assert all(isinstance(cid, tuple) and len(cid) == 2 for _, cid in learner.classes)
    best = learner.proposals()["H2O"]  # ranked by the reward's score: exact first
    assert best["exact"] == max(c[2] / c[0] for c in learner.classes.values())


def test_mean_episode_reward_scores_and_tallies_every_decision_alike():
    args = rspg.Args(target="H2O", species="hydrogen=8,oxygen=4", iterations=40, batch=4,
                     decisions=2, episode_reward="mean")
    learner = rspg.Learner(args, rspg.env_kwargs(args))
    seen = []
    decide = learner.env.decide

    def spy(actions):  # every decision's infos, as the learner gets them
        res = decide(actions)
        seen.append([r[4] for r in res])
        return res

    learner.env.decide = spy
    rewards = {}
    learner.update = lambda xs, zs, r, t: rewards.setdefault("r", r)
    learner.generation(0)
    want = [(a["graded"] + b["graded"]) / 2 for a, b in zip(*seen, strict=True)]
    assert rewards["r"].tolist() == pytest.approx(want)
    by_class: dict = {}
    for a, b in zip(*seen, strict=True):
        by_class.setdefault((a["class_id"], b["class_id"]), []).append(
            ((a["graded"] + b["graded"]) / 2, (a["exact"] + b["exact"]) / 2))
    for (_, cid), (n, sg, sx, *_) in learner.classes.items():
        got = by_class[cid]
        assert n == len(got)
        assert sg == pytest.approx(sum(g for g, _ in got))
        assert sx == pytest.approx(sum(x for _, x in got))
    # the default: the last decision's score alone
    last = rspg.Learner(rspg.Args(target="H2O", species="hydrogen=8,oxygen=4", iterations=40,
                                  batch=4, decisions=2), rspg.env_kwargs(args))
    assert last._score(({"graded": 0.2}, {"graded": 0.6})) == 0.6
    assert learner._score(({"graded": 0.2}, {"graded": 0.6})) == pytest.approx(0.4)


def test_open_loop_inputs_see_only_the_decision_index():
    x = rspg.policy_inputs(np.ones((3, 7), np.float32), 1, 2, "open", torch)
    assert x.tolist() == [[0.0, 1.0]] * 3
    o = np.arange(6, dtype=np.float32).reshape(2, 3)
    assert torch.equal(rspg.policy_inputs(o, 0, 2, "closed", torch), torch.as_tensor(o))
    args = rspg.Args(target="H2O", species="hydrogen=8,oxygen=4", iterations=20, batch=4,
                     decisions=2, inputs="open")
    learner = rspg.Learner(args, rspg.env_kwargs(args))
    assert learner.policy.net[0].in_features == 2


def test_greedy_closed_loop_episodes_follow_the_mode_at_each_decision(tmp_path):
    from swarm_chem_env.design.vector import BondDesignVectorEnv

    _run(tmp_path, "--budget", "8", "--batch", "8", "--decisions", "2", "--iterations", "30")
    env = BondDesignVectorEnv(3, target="H2O", species="hydrogen=8,oxygen=4", iterations=30,
                              decisions=2)
    pol = rspg.load_policy(tmp_path / "policy.pt", env.single_observation_space.shape[0], 2, 4)
    a = rspg.greedy_episodes(pol, env, [5, 6, 7], "closed")
    b = rspg.greedy_episodes(pol, env, [5, 6, 7], "closed")
    assert a == b and len(a) == 3
    for info in a:
        assert len(info["schedule"]) == 2 and info["decision"] == 2
        assert 0.0 <= info["exact"] <= info["graded"] <= 1.0


def test_most_likely_is_the_exact_top_k_of_the_joint():
    import itertools

    pol = rspg.Policy(3, 2, 2, 0, "flat", torch)  # heads [2, 3, 3] x 2 species
    torch.manual_seed(0)
    with torch.no_grad():
        pol.net[-1].weight.normal_()
        pol.net[-1].bias.normal_()
    o = torch.rand(1, 3)
    top = pol.most_likely(o, 5)
    with torch.no_grad():
        logps = [torch.log_softmax(lg[0], 0)
                 for lg in torch.split(pol.net(o), pol.sizes, dim=1)]
    joint = sorted((sum(float(lp[v]) for lp, v in zip(logps, z, strict=True)), z)
                   for z in itertools.product(*[range(n) for n in pol.sizes]))[::-1]
    assert [list(z) for _, z in joint[:5]] == top.tolist()
    assert top[0].tolist() == pol.mode(o)[0].tolist()


def test_rescore_reruns_the_best_classes_within_the_budget(tmp_path):
    s = _run(tmp_path, "--budget", "32", "--batch", "8", "--rescore", "2")
    assert s["episodes"] == 32 and s["iterations"] == 32 * 80  # 2 of the 4 generations re-score
    rows = list(csv.DictReader(open(tmp_path / "progress.csv")))
    assert [r["batch_mean_graded"] == "" for r in rows] == [False, False, True, True]
    args = rspg.Args(target="H2O", species="hydrogen=8,oxygen=4", iterations=60, batch=8)
    learner = rspg.Learner(args, rspg.env_kwargs(args))
    learner.generation(0)
    before = {k: v[0] for k, v in learner.classes.items()}
    top = ranked_keys(learner.classes, "H2O")[:8]
    learner.rescore(1)
    assert learner.episodes == 16
    for k in set(top):  # each re-run class got one more episode per copy in the batch
        assert learner.classes[k][0] == before[k] + top.count(k) + (
            8 - len(top) if k == top[-1] else 0)
    assert sum(v[0] for v in learner.classes.values()) == 16


def test_longer_rescoring_episodes_are_charged_in_full_and_decide_the_proposal(tmp_path):
    # train on 40-iteration episodes, re-score on 80: each re-scoring episode costs two
    # training episodes of the budget (48 x 40 = 16 x 40 + 2 x 8 x 80 iterations)
    s = _run(tmp_path, "--budget", "48", "--batch", "8", "--iterations", "40", "--rescore", "2",
             "--rescore-iterations", "80")
    assert s["iterations"] == 48 * 40 and s["episodes"] == 16 + 16
    args = rspg.Args(target="H2O", species="hydrogen=8,oxygen=4", iterations=40, batch=8,
                     rescore=1, rescore_iterations=80)
    learner = rspg.Learner(args, rspg.env_kwargs(args))
    learner.generation(0)
    trained = copy.deepcopy(learner.classes)
    learner.rescore(1)
    assert learner.classes == trained  # the long episodes are tallied apart
    assert learner.iterations == 8 * 40 + 8 * 80
    assert sum(v[0] for v in learner.rescored.values()) == 8
    best = min(learner.rescored.items(), key=lambda kv: kv[1].key(kv[0][1]))
    prop = learner.proposals()["H2O"]
    assert prop["class_id"] == best[0][1] and prop["episodes"] == best[1][0]


@pytest.mark.parametrize("argv, needle", [
    (["--rescore", "1", "--rescore-iterations", "100"], "expected a multiple of --iterations"),
    (["--rescore-iterations", "160"], "there is no re-scoring stage"),
])
def test_bad_rescore_iterations_one_clear_line(tmp_path, capsys, argv, needle):
    with pytest.raises(SystemExit):
        rspg.main([*SMALL, "--budget", "16", "--batch", "8", "--out", str(tmp_path), *argv])
    assert needle in capsys.readouterr().err


def test_rescore_schedules(tmp_path):
    s = _run(tmp_path, "--budget", "16", "--batch", "8", "--decisions", "2", "--iterations",
             "30", "--rescore", "1")
    assert s["episodes"] == 16 and s["iterations"] == 16 * 60
    assert s["proposal"]["episodes"] >= 2  # the proposal was re-run at least once


def test_composition_design_proposes_counts_and_constraints(tmp_path):
    s = rspg.main(["--target", "chain:3", "--species", "oxygen=1,carbon=1", "--composition",
                   "8", "--iterations", "40", "--budget", "24", "--batch", "8", "--rescore",
                   "1", "--out", str(tmp_path)])
    p = s["proposal"]
    assert sum(p["composition"].values()) == 8 and min(p["composition"].values()) >= 1
    assert len(p["action"]) == 2 + 2 * 3 and s["episodes"] == 24
    assert 0.0 <= p["exact"] <= p["graded"] <= 1.0


RELABEL = ["--targets", "H2O;ring:4;H2:0.5,O2:0.5", "--species", "hydrogen=8,oxygen=4",
           "--iterations", "60"]


def test_relabeling_tallies_every_episode_under_every_target_and_remembers_it(tmp_path):
    from swarm_chem_env.design.targets import score, score_many

    args = rspg.Args(targets="H2O;ring:4;H2:0.5,O2:0.5", species="hydrogen=8,oxygen=4",
                     iterations=60, batch=8, relabel=True)
    learner = rspg.Learner(args, rspg.env_kwargs(args))
    for g in range(3):
        learner.generation(g)
    specs = learner.relabel
    assert len(specs) == 3 and learner.episodes == 24 and learner.iterations == 24 * 60
    for t in specs:  # every episode counts for every target; relabeling simulates nothing
        assert sum(c[0] for k, c in learner.classes.items() if k[0] == t) == 24
    assert len(learner.outcomes) == 24
    # one molecule search for all targets scores each as score() does
    last = learner.outcomes[-1]
    syms = learner.config.symbols
    state = (last["species"], last["bonds"], last["bond_counts"], last["bounded"])
    for t, sc in zip(specs + ["chain:3", "star:4"],
                     score_many(specs + ["chain:3", "star:4"], *state, syms), strict=True):
        assert sc == score(t, *state, syms)
    with pytest.raises(ValueError, match="bridge"):
        score_many(["H2O", "bridge:4"], *state, syms)
    # the saved memory, relabeled afterwards, gives back the learner's own tallies
    rspg.save_outcomes(tmp_path / "outcomes.npz", learner.outcomes)
    memory = rspg.load_outcomes(tmp_path / "outcomes.npz")
    for t in specs:
        again = rspg.relabeled_classes(memory, t, syms)
        mine = {k: v for k, v in learner.classes.items() if k[0] == t}
        assert again.keys() == mine.keys()
        for k in mine:
            assert again[k][0] == mine[k][0]
            assert again[k][1] == pytest.approx(mine[k][1])
            assert again[k][2] == pytest.approx(mine[k][2])
    # ... and scores it against a target the learner never saw
    other = rspg.relabeled_classes(memory, "chain:3", syms)
    assert sum(c[0] for c in other.values()) == 24
    assert rspg.relabeled_classes(memory, "H2O", syms, iterations=61) == {}


def test_relabeling_reinforces_each_target_with_its_own_observation():
    args = rspg.Args(targets="H2O;ring:4", species="hydrogen=8,oxygen=4", iterations=60,
                     batch=8, relabel=True, hidden=8)
    learner = rspg.Learner(args, rspg.env_kwargs(args))
    seen = []
    learner.update = lambda obs, acts, rewards, targets: seen.append((obs, acts, rewards,
                                                                        targets))
    learner.generation(0)
    (obs,), (acts,), rewards, targets = seen[0]
    assert targets == ["H2O"] * 8 + ["ring:4"] * 8
    assert obs.shape[0] == acts.shape[0] == rewards.shape[0] == 16
    assert torch.equal(acts[:8], acts[8:])  # the same episodes, relabeled
    for k, t in enumerate(targets):
        assert np.array_equal(obs[k].numpy(), learner.target_obs[t])
    mine = [i for i in range(16) if targets[i] == learner.outcomes[i % 8]["target"]]
    assert len(mine) == 8  # each episode once under its own target


def test_relabel_run_writes_its_memory_rescoring_included(tmp_path):
    s = _run_relabel(tmp_path, "--budget", "40", "--batch", "8", "--rescore", "1")
    memory = rspg.load_outcomes(tmp_path / "outcomes.npz")
    assert len(memory["class_id"]) == s["episodes"] == 40  # 16 sampled + 3 x 8 re-scored
    assert set(memory["target"]) <= set(s["targets"])
    for t, prop in s["per_target"].items():  # the memory relabeled is the run's own tally
        best = rspg.best_classes(rspg.relabeled_classes(memory, t, ("H", "O")))[t]
        assert best == prop


def _run_relabel(tmp_path, *extra) -> dict:
    with contextlib.redirect_stdout(io.StringIO()):
        return rspg.main([*RELABEL, "--relabel", "--out", str(tmp_path), *extra])


@pytest.mark.parametrize("argv, needle", [
    (["--decisions", "2"], "relabel: expected one decision per episode"),
    (["--inputs", "open"], "relabel: the policy must see the target"),
])
def test_bad_relabel_arguments_one_clear_line(tmp_path, capsys, argv, needle):
    with pytest.raises(SystemExit):
        rspg.main([*RELABEL, "--out", str(tmp_path), "--relabel", "--budget", "16", *argv])
    assert needle in capsys.readouterr().err
