#!/usr/bin/python3
"""Writes configs/manip/paper/<family>_<agent>.yaml and configs/{antmaze,humanoidmaze}/paper/<family>_<agent>.yaml:
every agent at the paper's offline scale on the eight families of its Table 1, with qam's
experiments/reproduce.py values per domain
(ColinQiyangLi/qam at f93efd2; the paper follows qam's offline setup). Each value's source is
written beside it. Where the paper's text and qam disagree, OTQL follows the paper and qam's agents
follow qam. These configs are for machines with GPUs or many cores (1M steps of 4x512 networks,
K = 10): `otql train --config configs/manip/paper/cube-double_otql.yaml task=cube-double-task2`.

  /usr/bin/python3 scripts/paper_configs.py [--check]   (--check: exit 1 if a file would change)
"""
import os
import sys

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
def out_dir(family):
    """configs/manip/paper for the manipulation families, configs/<robot>maze/paper for the mazes."""
    sub = family.split("-")[0] if family.startswith(("antmaze", "humanoidmaze")) else "manip"
    return os.path.join(ROOT, "configs", sub, "paper")
R = "qam reproduce.py"

# OGBench dataset domain of each family, as reproduce.py names it (its "-sparse" domains set --sparse).
FAMILIES = {
    "cube-double": "cube-double-play",
    "cube-triple": "cube-triple-play",
    "scene": "scene-play-sparse",
    "puzzle-3x3": "puzzle-3x3-play-sparse",
    "antmaze-large": "antmaze-large-navigate",
    "antmaze-giant": "antmaze-giant-navigate",
    "humanoidmaze-medium": "humanoidmaze-medium-navigate",
    "humanoidmaze-large": "humanoidmaze-large-navigate",
}
LOCO = ("antmaze-large-navigate", "antmaze-giant-navigate", "humanoidmaze-medium-navigate",
        "humanoidmaze-large-navigate")

# Per-domain agent values: reproduce.py's agent_params, line ranges of its blocks.
PER_DOMAIN = {
    "ifql": ("24-36", {d: {"kappa": v} for d, v in
             {"puzzle-3x3-play-sparse": 0.95, "scene-play-sparse": 0.9, "cube-double-play": 0.9, "cube-triple-play": 0.95,
              "antmaze-large-navigate": 0.9, "humanoidmaze-medium-navigate": 0.7, "antmaze-giant-navigate": 0.8,
              "humanoidmaze-large-navigate": 0.8}.items()}),
    "cgql": ("37-49", {"puzzle-3x3-play-sparse": {"inv_temp": 10.0, "guidance_coef": 0.1},
                       "scene-play-sparse": {"inv_temp": 10.0, "guidance_coef": 0.1},
                       "cube-double-play": {"inv_temp": 10.0, "guidance_coef": 0.01},
                       "cube-triple-play": {"inv_temp": 10.0, "guidance_coef": 0.1},
                       "antmaze-large-navigate": {"inv_temp": 10.0, "guidance_coef": 0.1},
                       "humanoidmaze-medium-navigate": {"inv_temp": 10.0, "guidance_coef": 0.01},
                       "antmaze-giant-navigate": {"inv_temp": 10.0, "guidance_coef": 0.1},
                       "humanoidmaze-large-navigate": {"inv_temp": 10.0, "guidance_coef": 0.01}}),
    "dsrl": ("76-88", {d: {"noise_bound": v} for d, v in
             {"puzzle-3x3-play-sparse": 1.0, "scene-play-sparse": 0.4, "cube-double-play": 1.0, "cube-triple-play": 1.4,
              "antmaze-large-navigate": 0.8, "humanoidmaze-medium-navigate": 0.6, "antmaze-giant-navigate": 1.2,
              "humanoidmaze-large-navigate": 0.8}.items()}),
    "fedit": ("89-101", {d: {"edit": {"scale": v}} for d, v in
              {"puzzle-3x3-play-sparse": 0.2, "scene-play-sparse": 0.2, "cube-double-play": 0.2, "cube-triple-play": 0.3,
               "antmaze-large-navigate": 0.2, "humanoidmaze-medium-navigate": 0.5, "antmaze-giant-navigate": 0.3,
               "humanoidmaze-large-navigate": 0.1}.items()}),
    "fql": ("102-114", {d: {"alpha": v} for d, v in
            {"puzzle-3x3-play-sparse": 300.0, "scene-play-sparse": 300.0, "cube-double-play": 300.0, "cube-triple-play": 30.0,
             "antmaze-large-navigate": 3.0, "humanoidmaze-medium-navigate": 30.0, "antmaze-giant-navigate": 3.0,
             "humanoidmaze-large-navigate": 30.0}.items()}),
    "fawac": ("115-127", {d: {"inv_temp": v} for d, v in
              {"puzzle-3x3-play-sparse": 0.8, "scene-play-sparse": 6.4, "cube-double-play": 0.8, "cube-triple-play": 0.8,
               "antmaze-large-navigate": 6.4, "humanoidmaze-medium-navigate": 6.4, "antmaze-giant-navigate": 0.8,
               "humanoidmaze-large-navigate": 0.8}.items()}),
    "qam": ("128-140", {d: {"inv_temp": v} for d, v in
            {"puzzle-3x3-play-sparse": 3.0, "scene-play-sparse": 1.0, "cube-double-play": 1.0, "cube-triple-play": 3.0,
             "antmaze-large-navigate": 10.0, "humanoidmaze-medium-navigate": 3.0, "antmaze-giant-navigate": 3.0,
             "humanoidmaze-large-navigate": 3.0}.items()}),
    "qam_edit": ("141-153", {"puzzle-3x3-play-sparse": {"inv_temp": 1.0, "edit": {"scale": 0.1}},
                            "scene-play-sparse": {"inv_temp": 1.0, "edit": {"scale": 0.0}},
                            "cube-double-play": {"inv_temp": 1.0, "edit": {"scale": 0.0}},
                            "cube-triple-play": {"inv_temp": 3.0, "edit": {"scale": 0.1}},
                            "antmaze-large-navigate": {"inv_temp": 1.0, "edit": {"scale": 0.1}},
                            "humanoidmaze-medium-navigate": {"inv_temp": 3.0, "edit": {"scale": 0.1}},
                            "antmaze-giant-navigate": {"inv_temp": 10.0, "edit": {"scale": 0.1}},
                            "humanoidmaze-large-navigate": {"inv_temp": 3.0, "edit": {"scale": 0.1}}}),
    "qam_fql": ("154-166", {"puzzle-3x3-play-sparse": {"inv_temp": 3.0, "fql_alpha": 0.0},
                           "scene-play-sparse": {"inv_temp": 1.0, "fql_alpha": 300.0},
                           "cube-double-play": {"inv_temp": 1.0, "fql_alpha": 0.0},
                           "cube-triple-play": {"inv_temp": 10.0, "fql_alpha": 300.0},
                           "antmaze-large-navigate": {"inv_temp": 3.0, "fql_alpha": 30.0},
                           "humanoidmaze-medium-navigate": {"inv_temp": 1.0, "fql_alpha": 30.0},
                           "antmaze-giant-navigate": {"inv_temp": 3.0, "fql_alpha": 30.0},
                           "humanoidmaze-large-navigate": {"inv_temp": 0.3, "fql_alpha": 30.0}}),
    "rebrac": ("167-179", {"puzzle-3x3-play-sparse": {"alpha_actor": 0.1, "actor_noise": 0.0},
                          "scene-play-sparse": {"alpha_actor": 0.03, "actor_noise": 0.0},
                          "cube-double-play": {"alpha_actor": 0.01, "actor_noise": 0.0},
                          "cube-triple-play": {"alpha_actor": 0.01, "actor_noise": 0.2},
                          "antmaze-large-navigate": {"alpha_actor": 0.01, "actor_noise": 0.0},
                          "humanoidmaze-medium-navigate": {"alpha_actor": 0.01, "actor_noise": 0.0},
                          "antmaze-giant-navigate": {"alpha_actor": 0.01, "actor_noise": 0.0},
                          "humanoidmaze-large-navigate": {"alpha_actor": 0.01, "actor_noise": 0.1}}),
    "qsm": ("193-205", {"puzzle-3x3-play-sparse": {"inv_temp": 10.0, "alpha": 30.0},
                       "scene-play-sparse": {"inv_temp": 3.0, "alpha": 30.0},
                       "cube-double-play": {"inv_temp": 1.0, "alpha": 10.0},
                       "cube-triple-play": {"inv_temp": 10.0, "alpha": 10.0},
                       "antmaze-large-navigate": {"inv_temp": 10.0, "alpha": 10.0},
                       "humanoidmaze-medium-navigate": {"inv_temp": 10.0, "alpha": 30.0},
                       "antmaze-giant-navigate": {"inv_temp": 10.0, "alpha": 10.0},
                       "humanoidmaze-large-navigate": {"inv_temp": 10.0, "alpha": 30.0}}),
    "dac": ("206-218", {d: {"alpha": v} for d, v in
            {"puzzle-3x3-play-sparse": 1.0, "scene-play-sparse": 1.0, "cube-double-play": 3.0, "cube-triple-play": 0.3,
             "antmaze-large-navigate": 0.3, "humanoidmaze-medium-navigate": 1.0, "antmaze-giant-navigate": 0.3,
             "humanoidmaze-large-navigate": 0.3}.items()}),
}

BIG = [512, 512, 512, 512]
CRITIC = {"num_critics": 10, "hidden": BIG, "layer_norm": True, "tau": 0.005, "rho": 0.5}
# The networks each agent has, at the paper's size (4x512; qam: actor_hidden_dims and
# value_hidden_dims (512,)*4, num_qs 10 (reproduce.py:288, 294-295); the paper: MLPs 4 x 512, K = 10).
NETS = {
    "flow_bc": {"flow": {"hidden": BIG}},
    "otql": {"flow": {"hidden": BIG}, "critic": CRITIC},
    "fql": {"flow": {"hidden": BIG}, "actor_hidden": BIG, "critic": CRITIC},
    "qc": {"flow": {"hidden": BIG}, "critic": CRITIC},
    "ewfm": {"flow": {"hidden": BIG}, "critic": CRITIC},
    "qam": {"flow": {"hidden": BIG}, "critic": CRITIC},
    "qam_fql": {"flow": {"hidden": BIG}, "critic": CRITIC},
    "qam_edit": {"flow": {"hidden": BIG}, "critic": CRITIC, "edit": {"hidden": BIG}},
    "ifql": {"flow": {"hidden": BIG}, "critic": CRITIC, "value_hidden": BIG},
    "fawac": {"flow": {"hidden": BIG}, "critic": CRITIC, "value_hidden": BIG},
    "fedit": {"flow": {"hidden": BIG}, "critic": CRITIC, "edit": {"hidden": BIG}},
    "cgql": {"flow": {"hidden": BIG}, "critic": CRITIC},
    "qsm": {"actor_hidden": BIG, "critic": CRITIC},
    "dac": {"actor_hidden": BIG, "critic": CRITIC},
    "rebrac": {"actor_hidden": BIG, "critic": CRITIC},
    "dsrl": {"flow": {"hidden": BIG}, "actor_hidden": BIG, "critic": CRITIC, "noise_critic": CRITIC},
}
# OTQL: the paper's per-environment table (cube-double, cube-triple, scene, puzzle-3x3): lambda 0.4,
# w_max 10, N 5, NFE 2 -- the paper, not qam (which has no OTQL).
OTQL = {"num_samples": 5, "flow": {"nfe": 2}, "coupling": {"lambda": 0.4, "w_max": 10.0}}
# The paper's table for the mazes: antmaze-large/giant lambda 2, w_max 3, N 1, NFE 2;
# humanoidmaze-medium/large lambda 5, w_max 1, N 1, NFE 2 (no chunking, no best-of-N beyond 1).
OTQL_MAZE = {
    "antmaze": {"num_samples": 1, "flow": {"nfe": 2}, "coupling": {"lambda": 2.0, "w_max": 3.0}},
    "humanoidmaze": {"num_samples": 1, "flow": {"nfe": 2}, "coupling": {"lambda": 5.0, "w_max": 1.0}},
}
NOT_QAM = {
    "otql": "the paper's per-environment table (Sec. 5 / appendix)",
    "qc": "ColinQiyangLi/qc (no QC in qam): its agents/acfql.py best-of-n, N 32 (agents/qc.yaml)",
    "ewfm": "the paper gives no offline EWFM setting: agents/ewfm.yaml's values",
    "flow_bc": "plain CFM: agents/flow_bc.yaml",
}


def yaml_value(v):
    if isinstance(v, bool):
        return "true" if v else "false"
    if isinstance(v, float):
        return repr(v)
    if isinstance(v, list):
        return "[" + ", ".join(yaml_value(x) for x in v) + "]"
    if isinstance(v, dict):
        return "{" + ", ".join(f"{k}: {yaml_value(x)}" for k, x in v.items()) + "}"
    return str(v)


def merge(a, b):
    out = dict(a)
    for k, v in b.items():
        out[k] = merge(out[k], v) if isinstance(v, dict) and isinstance(out.get(k), dict) else v
    return out


def render(family, domain, agent):
    sparse = domain.endswith("-sparse")
    loco = domain in LOCO
    robot = family.split("-")[0]
    gamma = 0.995 if ("giant" in domain or "humanoid" in domain) else 0.99
    # Every agent's own settings come from its CPU-sized file in configs/manip/agents/ (the one
    # place all of them exist); everything a domain changes is set below.
    agents_dir = "../../manip/agents" if loco else "../agents"
    lines = [
        f"# {agent} on {family} at the paper's offline scale; written by scripts/paper_configs.py (do not edit).",
        "# Protocol (qam experiments/reproduce.py:251-297 and main.py; the paper's offline settings):",
        "# 1M gradient steps, batch 256, chunks of 5 on manipulation and none on the mazes, gamma 0.99",
        "# (0.995 on giant and humanoid mazes), rho 0.5 (0 on humanoidmaze), K = 10, 4x512 MLPs,",
        "# evaluations every 50k steps of 50 episodes (main.py:28, 34). Any task of the",
        f"# family: task={family}-taskK. Not run on the 2-core CPU machine (the CPU-sized configs are",
        (f"# configs/{robot}/<maze>_<agent>.yaml where they exist)." if loco else
         f"# configs/manip/{family}-task1_<agent>.yaml where they exist)."),
        f"base: [../train_base.yaml, {agents_dir}/{agent}.yaml]",
        f"task: {family}-task1",
        "dataset:",
        f"  path: ../../../datasets/{family}-{'navigate' if loco else 'play'}.h5  # relative to this file",
        "runner:",
        "  steps: 1000000          # reproduce.py:251 offline_steps",
        "  batch: 256              # reproduce.py:296",
        ("  horizon: 1              # reproduce.py:280-281: no chunking on the ant and humanoid mazes" if loco else
         "  horizon: 5              # reproduce.py:283: chunks of 5 for all manipulation tasks"),
        (f"  gamma: {gamma}{' ' * (17 - len(str(gamma)))}# reproduce.py:292 (0.995 on giant / humanoid mazes)"),
        "  eval_every: 50000       # reproduce.py:251 eval_interval",
        "  eval_episodes: 50       # qam main.py:34",
        "  checkpoint_every: 50000 # reproduce.py:251 save_interval",
        "  log_every: 5000         # qam main.py:27",
    ]
    if sparse:
        lines.append("  sparse_reward: true     # reproduce.py:290: --sparse on the *-sparse domains")
    agent_cfg = dict(NETS[agent])
    if "humanoid" in domain:  # reproduce.py:297: rho 0 on humanoidmaze
        for k in ("critic", "noise_critic"):
            if k in agent_cfg:
                agent_cfg[k] = merge(agent_cfg[k], {"rho": 0.0})
    if agent == "otql":
        agent_cfg = merge(agent_cfg, OTQL_MAZE[robot] if loco else OTQL)
    lines.append("agent:")
    lines.append(f"  # networks: 4x512, K = 10, rho {0.0 if 'humanoid' in domain else 0.5} (reproduce.py:288, 294-297; the paper's settings)")
    domain_keys = {}
    if agent in PER_DOMAIN:
        span, table = PER_DOMAIN[agent]
        domain_keys = table[domain]
        agent_cfg = merge(agent_cfg, domain_keys)
    for k, v in agent_cfg.items():
        note = f"  # {R}:{PER_DOMAIN[agent][0]}, {domain}" if k in domain_keys else ""
        lines.append(f"  {k}: {yaml_value(v)}{note}")
    if agent in NOT_QAM:
        lines.append(f"  # {NOT_QAM[agent]}")
    return "\n".join(lines) + "\n"


def main():
    check = "--check" in sys.argv[1:]
    stale = []
    for family, domain in FAMILIES.items():
        os.makedirs(out_dir(family), exist_ok=True)
        for agent in NETS:
            path = os.path.join(out_dir(family), f"{family}_{agent}.yaml")
            text = render(family, domain, agent)
            old = open(path).read() if os.path.exists(path) else None
            if old != text:
                stale.append(path)
                if not check:
                    with open(path + ".tmp", "w") as f:
                        f.write(text)
                    os.replace(path + ".tmp", path)
    if check and stale:
        print("scripts/paper_configs.py: out of date: " + ", ".join(stale), file=sys.stderr)
        return 1
    print(f"{len(FAMILIES) * len(NETS)} configs in configs/{{manip,antmaze,humanoidmaze}}/paper" + (" (up to date)" if check else ""))
    return 0


if __name__ == "__main__":
    sys.exit(main())
