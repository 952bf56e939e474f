"""`paddysim scenarios`: the shipped scenarios and families with their one-line
descriptions; ``--family NAME --show N`` prints members of a family."""

from __future__ import annotations

import argparse

from perception.clitools import bounded, seed

MAX_SHOW = 1000


def register(subparsers: argparse._SubParsersAction) -> None:
    p = subparsers.add_parser("scenarios", help="list shipped scenarios and families; "
                                                "--family NAME --show N prints members")
    p.add_argument("--family", default=None, metavar="NAME",
                   help="a shipped family name or the path of a family file")
    p.add_argument("--show", type=bounded(int, 1, MAX_SHOW), default=None, metavar="N",
                   help="with --family: print N members (default 5)")
    p.add_argument("--seed", type=seed, default=None,
                   help="with --family: the first member's seed (default: the file's seed)")
    p.add_argument("--split", default=None,
                   help="with --family: members of this split only (train, heldout, …)")
    p.set_defaults(func=main)


def main(args: argparse.Namespace) -> int:
    from paddysim.scenario import available, load_scenario
    from paddysim.scenario.loader import families
    from perception.errors import InputError

    if args.family is None:
        for flag, given in (("--show", args.show), ("--seed", args.seed),
                            ("--split", args.split)):
            if given is not None:
                raise InputError(f"{flag} needs --family NAME (the family whose members to "
                                 "print)")
        _list(available(), families(), load_scenario)
        return 0
    return _show(args)


def _list(names: dict, fams: dict, load) -> None:
    rows = []
    for name in names:
        sc = load(name)
        tags = f"  [{', '.join(sc.tags)}]" if sc.tags else ""
        rows.append((name, f"{sc.description}{tags}"))
    for name in fams:
        sc = load(name)
        splits = sc.family.splits
        what = f"family; splits {', '.join(splits)}" if splits else "family"
        tags = f"; {', '.join(sc.tags)}" if sc.tags else ""
        rows.append((name, f"{sc.description}  [{what}{tags}]"))
    width = max((len(n) for n, _ in rows), default=0)
    for name, text in rows:
        print(f"{name:<{width}}  {text}")


def _show(args: argparse.Namespace) -> int:
    from paddysim.scenario.loader import load_family

    fam = load_family(args.family)
    start = fam.default_seed if args.seed is None else args.seed
    seeds = fam.members(start, args.show or 5, args.split)
    if fam.splits:
        rule = "; ".join(f"{name}: seed % {fam.modulo} in {', '.join(map(str, rems))}"
                         for name, rems in fam.splits.items())
        print(f"family {fam.name} ({rule})")
    else:
        print(f"family {fam.name}")
    for s in seeds:
        data = fam.resolve(s)
        split = fam.split_of(s)
        n = len(data["actors"])
        print(f"seed {s}{f' ({split})' if split else ''}: {n} actor{'s' * (n != 1)}")
        for actor in data["actors"]:
            print("  " + summary(actor))
    return 0


def _num(x: float) -> str:
    return f"{x:.2f}".rstrip("0").rstrip(".") if x != int(x) else f"{int(x)}"


def _xy(v: list) -> str:
    return f"({_num(v[0])}, {_num(v[1])})"


def _when(when: dict) -> str:
    parts = []
    for key, cond in when.items():
        if key == "after":
            parts.append(f"after actor {cond['actor']} step {cond['step']}")
        elif key == "machine_passes":
            parts.append("machine passes " + (f"{_num(cond['along'])} m" if "along" in cond
                                              else _xy(cond["point"])))
        else:
            ops = {"lt": "<", "le": "<=", "gt": ">", "ge": ">="}
            parts.append(" ".join(f"{key} {ops[op]} {_num(v)}" for op, v in cond.items()))
    return "when " + " and ".join(parts) + ": "


def step_summary(step: dict) -> str:
    """One script step in a few words: ``pause 3.2 s``, ``walk_to (-4.1, 0.3) at 0.72 m/s``."""
    when = _when(step["when"]) if step.get("when") else ""
    if step["walk_to"] is not None:
        speed = f" at {_num(step['speed'])} m/s" if step["speed"] is not None else ""
        text = f"walk_to {_xy(step['walk_to'])}{speed}"
    elif step["pause"] is not None:
        text = f"pause {_num(step['pause'])} s"
    elif step["posture"] is not None:
        text = step["posture"] + (f" for {_num(step['for'])} s" if step["for"] is not None
                                  else "")
    elif step["turn_to"] is not None:
        text = f"turn_to {_num(step['turn_to'])}"
    elif step["wander"] is not None:
        w = step["wander"]
        text = f"wander {_num(w['radius'])} m for {_num(w['for'])} s"
    else:
        f = step["follow"]
        text = f"follow actor {f['actor']} at {_num(f['distance'])} m"
    return when + text


def summary(actor: dict) -> str:
    """A validated actor in one line: id, kind, start, heading, height, posture, looks
    given, whether it yields, and its script steps."""
    extra = "".join(f" {key} {_num(actor[key])}" for key in ("height", "shoulder")
                    if actor[key] is not None)
    if actor["posture"]:
        extra += f" {actor['posture']}"
    looks = {k: v for k, v in (actor["looks"] or {}).items() if v is not None}
    if looks:
        extra += " looks " + ",".join(
            f"{k}={_num(v) if isinstance(v, float) else v}" for k, v in looks.items())
    if actor["yield"]:
        extra += " yields"
    steps = "; ".join(step_summary(s) for s in actor["script"]) or "no script"
    return (f"#{actor['id']} {actor['kind']} at {_xy(actor['start'])} heading "
            f"{_num(actor['heading'])}{extra} | {steps}")
