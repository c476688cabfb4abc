"""``vgn``: the command line. Options are generated from the configuration dataclasses.

    vgn detect    --observation OBS.npz --checkpoint CKPT --out GRASPS.json
    vgn generate  --out DIR --scene pile --objects blocks --grasps N --seed S
    vgn train     --data DIR [DIR ...] --out CKPT
    vgn benchmark --checkpoint CKPT --scene pile --objects blocks --rounds N --seed S --out DIR
    vgn objects
"""

from __future__ import annotations

import argparse
import dataclasses
import re
import shlex
import sys
import types
import typing

__all__ = ["main"]


def _field_docs(cls) -> dict[str, str]:
    """Parse the ``Attributes:`` section of a dataclass docstring."""
    doc = cls.__doc__ or ""
    out: dict[str, str] = {}
    if "Attributes:" not in doc:
        return out
    body = doc.split("Attributes:", 1)[1]
    current = None
    for line in body.splitlines():
        m = re.match(r"^\s{4,8}([a-z_][a-z_, ]*):\s*(.*)$", line)
        if m:
            names = [n.strip() for n in m.group(1).split(",")]
            for n in names:
                out[n] = m.group(2)
            current = names
        elif current and line.strip():
            for n in current:
                out[n] += " " + line.strip()
    return out


def _base_type(tp):
    origin = typing.get_origin(tp)
    if origin in (typing.Union, types.UnionType):
        args = [a for a in typing.get_args(tp) if a is not type(None)]
        return _base_type(args[0])
    if origin in (list, tuple):
        return _base_type(typing.get_args(tp)[0]), True
    return tp


def add_dataclass_args(parser: argparse.ArgumentParser, cls, *, skip: tuple[str, ...] = (),
                       required: tuple[str, ...] = (), choices: dict | None = None) -> None:
    docs = _field_docs(cls)
    hints = typing.get_type_hints(cls)
    for f in dataclasses.fields(cls):
        if f.name in skip:
            continue
        tp = _base_type(hints[f.name])
        nargs = None
        if isinstance(tp, tuple):
            tp, nargs = tp[0], "+"
        flag = "--" + f.name.replace("_", "-")
        kw: dict = {"help": docs.get(f.name, "")}
        if f.default is not dataclasses.MISSING:
            default = f.default
        elif f.default_factory is not dataclasses.MISSING:  # type: ignore[misc]
            default = f.default_factory()  # type: ignore[misc]
        else:
            default = None
        if tp is bool:
            kw["action"] = argparse.BooleanOptionalAction
            kw["default"] = default
        else:
            kw["type"] = tp
            kw["default"] = default
            if nargs:
                kw["nargs"] = nargs
        if choices and f.name in choices:
            kw["choices"] = choices[f.name]
        if f.name in required or (default is None and f.default is dataclasses.MISSING):
            kw["required"] = True
        if kw.get("default") is not None and "required" not in kw:
            kw["help"] += f" (default: {kw['default']})"
        parser.add_argument(flag, dest=f.name, **kw)


def _config(cls, args: argparse.Namespace, **extra):
    names = {f.name for f in dataclasses.fields(cls)}
    values = {k: v for k, v in vars(args).items() if k in names}
    values.update(extra)
    if "objects" in values and values["objects"] is not None:
        values["objects"] = str(values["objects"])
    return cls(**values)


def _cmd_objects(args) -> int:
    import numpy as np

    from vgn.sim.objects import list_object_sets

    print(f"{'name':<16} {'objects':>7}  {'scale':>5}  {'size cm (min / median / max)':>28}  description")
    for s in list_object_sets():
        z = 100 * s.sizes()
        size = f"{z.min():.1f} / {np.median(z):.1f} / {z.max():.1f}"
        print(f"{s.name:<16} {len(s):>7}  {s.global_scale:>5.2f}  {size:>28}  {s.description}")
    print("(sizes: largest extent of the collision shapes, of up to 24 objects, at 0.9 x the set's scale)")
    print("\nAny folder of URDFs can be passed by path, e.g. --objects ../shared/vgn-data/urdfs/pile/train")
    return 0


def _cmd_generate(args) -> int:
    from vgn.data.generate import GenerateConfig, generate

    cfg = _config(GenerateConfig, args)
    m = generate(cfg, command=" ".join(shlex.quote(a) for a in ["vgn"] + sys.argv[1:]))
    rate = m["labels"] / max(m["generation_seconds"], 1e-9) * 3600
    print(f"{cfg.out}: {m['labels']} labels ({m['positives']} positive, "
          f"{100 * m['positives'] / max(m['labels'], 1):.1f} %) in {m['scenes']} scenes; "
          f"{rate:,.0f} labels per worker-hour")
    return 0


def _cmd_detect(args) -> int:
    from vgn.observation import detect_file

    detect_file(args)
    return 0


def _cmd_train(args) -> int:
    from vgn.train import TrainConfig, train

    cfg = _config(TrainConfig, args)
    train(cfg, command=" ".join(shlex.quote(a) for a in ["vgn"] + sys.argv[1:]))
    return 0


def _cmd_benchmark(args) -> int:
    from vgn.benchmark import BenchmarkConfig, run_benchmark

    cfg = _config(BenchmarkConfig, args)
    run_benchmark(cfg)
    return 0


def build_parser() -> argparse.ArgumentParser:
    from vgn.detection import STRATEGIES
    from vgn.sim.scene import SCENE_KINDS

    parser = argparse.ArgumentParser(prog="vgn", description="VGN grasp detection: data, training, benchmark, detection")
    sub = parser.add_subparsers(dest="command", required=True)

    p = sub.add_parser("detect", help="detect grasps in a recorded observation")
    p.add_argument("--observation", required=True,
                   help="an .npz observation (depth_imgs, intrinsic, extrinsics[, size]), or an original "
                        "VGN raw scene file ROOT/scenes/<id>.npz next to ROOT/setup.json")
    p.add_argument("--checkpoint", required=True, help="checkpoint file (ours, or the original release's .pth)")
    p.add_argument("--out", required=True, help="grasp JSON file to write")
    p.add_argument("--threshold", type=float, default=0.9, help="quality threshold epsilon (default: 0.9)")
    p.add_argument("--sigma", type=float, default=1.0, help="Gaussian smoothing of quality, voxels (default: 1.0)")
    p.add_argument("--strategy", choices=STRATEGIES, default="random", help="grasp order (default: random)")
    p.add_argument("--seed", type=int, default=0, help="seed of the random strategy (default: 0)")
    p.set_defaults(func=_cmd_detect)

    from vgn.data.generate import GenerateConfig

    p = sub.add_parser("generate", help="generate a labelled dataset")
    from vgn.sim.world import RENDERERS

    add_dataclass_args(p, GenerateConfig, skip=(), choices={"scene": SCENE_KINDS, "renderer": RENDERERS})
    p.set_defaults(func=_cmd_generate)

    from vgn.train import BALANCE_MODES, TrainConfig

    p = sub.add_parser("train", help="train a network on datasets")
    add_dataclass_args(p, TrainConfig, choices={"balance": BALANCE_MODES})
    p.set_defaults(func=_cmd_train)

    from vgn.benchmark import BenchmarkConfig

    p = sub.add_parser("benchmark", help="clutter-removal benchmark")
    add_dataclass_args(p, BenchmarkConfig, choices={"scene": SCENE_KINDS, "strategy": STRATEGIES})
    p.set_defaults(func=_cmd_benchmark)

    p = sub.add_parser("objects", help="list the object sets")
    p.set_defaults(func=_cmd_objects)
    return parser


def main(argv: list[str] | None = None) -> int:
    parser = build_parser()
    args = parser.parse_args(argv)
    try:
        return int(args.func(args) or 0)
    except (ValueError, FileNotFoundError, RuntimeError) as exc:
        print(f"vgn {args.command}: error: {exc}", file=sys.stderr)
        return 2


if __name__ == "__main__":
    sys.exit(main())
