"""Scene-batched training.

One sample is one scene: its 40^3 grid and all of its labelled grasps. The network runs
once per scene and the three heads only at the labelled voxels
(:meth:`vgn.network.ConvNet.heads_at`), which gives the same loss and gradients as dense
heads at a fraction of the cost.

Loss (as the original): BCE(quality, label) + label * (rotation loss + w * MSE(width)),
with the rotation loss 1 - |<q_pred, q>| taken as the minimum over the grasp's two
symmetric quaternions (q, and q turned by pi about the grasp's z axis) and widths in
voxel units. Class balance: every loss term of a positive is weighted by
n_negative / n_positive (no data thrown away), which makes the loss that of a balanced set
in which each positive appears that many times, so a threshold of 0.9 means what it meant
for the original checkpoint.

The samples, their augmentation and the class balance are :mod:`vgn.train_data`'s.
"""

from __future__ import annotations

import csv
import math
import time
from dataclasses import asdict, dataclass, replace
from pathlib import Path
from typing import Any, Literal

import numpy as np
import torch
import torch.nn.functional as F

from vgn.data.generate import DatasetError
from vgn.data.render import ViewMix
from vgn.errors import ConfigError
from vgn.heldout import SPLIT_FILE
from vgn.network import ConvNet, file_sha256, read_checkpoint, save_checkpoint
from vgn.precision import cpu_precision
from vgn.train_data import (
    BALANCE_MODES,
    VOXEL,
    Balance,
    N,
    Scene,
    augment_scene,
    class_balance,
    dataset_groups,
    dataset_weights,
    load_scenes,
    load_scenes_counted,
    mirror_grasps,
    parse_positive_scale,
    render_scenes,
    scale_weights,
    split_scenes,
    weight_of,
)  # fmt: skip

__all__ = [
    "TrainConfig",
    "train",
    "scene_loss",
    "collate",
    "evaluate",
    # the training data's (vgn.train_data), here too
    "Scene",
    "load_scenes",
    "augment_scene",
    "mirror_grasps",
    "dataset_weights",
    "dataset_groups",
    "parse_positive_scale",
    "scale_weights",
    "N",
    "VOXEL",
    "BALANCE_MODES",
    "split_scenes",
]

Schedule = Literal["cosine", "constant"]
Device = Literal["auto", "cpu", "cuda"]


@dataclass(frozen=True)
class TrainConfig:
    """Configuration of ``vgn train``.

    Attributes:
        data: dataset directories (made by ``vgn generate``).
        out: checkpoint file to write: the epoch with the lowest validation loss (the
            latest epoch goes to ``<out>.last.pt`` after every epoch, for --resume; a .csv
            log and a .png plot of the curves are written next to it).
        epochs: passes over the training scenes.
        batch_size: scenes per batch.
        lr: Adam learning rate (the peak of the schedule).
        schedule: ``cosine`` (decay to 0 over the epochs, per step) or ``constant``.
        val_fraction: fraction of scenes held out for validation (split by scene).
        seed: seed of the split, the shuffling, augmentation and initialisation.
        width_weight: weight of the width MSE (voxel units) in the loss.
        augment: rotate and shift scenes.
        resume: checkpoint to resume from (weights, optimiser, epoch).
        init: checkpoint whose weights to start from (ours or the original release's), with
            a fresh optimiser and schedule: fine-tuning on new data. Not with --resume.
        balance: class balance of the loss. ``dataset`` (default): the positives of each
            ``--data`` directory are weighted by that directory's own n_neg / n_pos (each
            dataset balanced on its own, as the original balanced each dataset by dropping
            negatives), so that a quality of 0.9 means the same in scene types with different
            positive rates (packed scenes have a higher one than piles).
            ``objects``: the directories made with the same scene kind and object set (their
            manifests say) are balanced together, with their common n_neg / n_pos, so that
            datasets that differ only in how many objects a scene holds (``vgn generate
            --object-count``) keep their different positive rates, as one Poisson dataset of
            the original holds scenes of every size. ``global``: one weight for every positive,
            n_neg / n_pos of all training labels (checkpoints/README.md compares them).
        positive_scale: multiplies the positive weights of the balance above (training and
            validation loss alike): one number for every dataset, or ``KIND=S[,KIND=S]`` for
            the datasets of the named scene kinds (``pile``, ``packed``; as their manifests
            say), the others keeping 1. 1 (default) trains on a balanced set; s > 1 trains as
            if positives were s times as common, which moves the operating point: for a
            network that fits its loss, a quality of ε then stands for a balanced quality of
            ε / (ε + s (1 - ε)) (s = 1.5: ε 0.9 keeps grasps of balanced quality 0.857).
        device: auto, cpu or cuda.
        threads: torch CPU threads (0 = torch's default).
        max_scenes: use at most this many scenes (0 = all).
        exclude_heldout: drop the scenes that hold an object of the committed held-out split
            (``scenes/splits/original_family.json``, :mod:`vgn.heldout`); off only to retrain a
            checkpoint made before the split (``--no-exclude-heldout``).
        views: the cameras the samples are seen from: ``stored`` (the shards' grids, no
            rendering), or a mix such as ``random=0.4,side=0.3,sphere=0.3`` of the protocols of
            :mod:`vgn.data.render` (``random``: the generator's 1-6 views; ``side``: GIGA's one
            side view; ``sphere``: one view anywhere on the upper hemisphere; ``stored``: the
            recorded cameras), each scene rendered again from its recorded objects.
        noise_share: the share of those renders that get the Dex-Net depth noise (the
            benchmark's ``--depth-noise dexnet``), in [0, 1].
        render_variants: renders of each scene made before training (seeded by ``seed`` and the
            scene); each epoch draws one of them per training sample, validation sees the first.
        render_workers: processes that render them (one PyBullet world each).
        render_cache: a folder that keeps every render (named by its scene, the mix, the seed
            and the variant), so that the next run of the same mix reads them instead.
    """

    data: list[str]
    out: str
    epochs: int = 10
    batch_size: int = 32
    lr: float = 3e-4
    schedule: Schedule = "cosine"
    val_fraction: float = 0.1
    seed: int = 0
    width_weight: float = 0.01
    augment: bool = True
    resume: str | None = None
    init: str | None = None
    balance: Balance = "dataset"
    positive_scale: str = "1"
    device: Device = "auto"
    threads: int = 0
    max_scenes: int = 0
    exclude_heldout: bool = True
    views: str = "stored"
    noise_share: float = 0.0
    render_variants: int = 4
    render_workers: int = 1
    render_cache: str | None = None

    def __post_init__(self) -> None:
        if not self.data:
            raise ConfigError("train needs at least one --data directory")
        if self.epochs < 1 or self.batch_size < 1 or self.lr <= 0:
            raise ConfigError("epochs, batch_size and lr must be positive")
        if not 0.0 <= self.val_fraction < 1.0:
            raise ConfigError("val_fraction must be in [0, 1)")
        if self.schedule not in ("cosine", "constant"):
            raise ConfigError(f"schedule must be cosine or constant, got {self.schedule!r}")
        if self.resume and self.init:
            raise ConfigError("use --resume (go on with a run) or --init (start from its weights), not both")
        if self.balance not in BALANCE_MODES:
            raise ConfigError(f"balance must be one of {', '.join(BALANCE_MODES)}, got {self.balance!r}")
        parse_positive_scale(self.positive_scale)
        if self.device not in ("auto", "cpu", "cuda"):
            raise ConfigError(f"device must be auto, cpu or cuda, got {self.device!r}")
        self.view_mix()  # names the bad protocol or share
        if self.render_variants < 1 or self.render_workers < 1:
            raise ConfigError("render_variants and render_workers must be at least 1")

    def view_mix(self) -> ViewMix | None:
        """The cameras of :mod:`vgn.data.render` the samples are rendered from, or None for
        the stored grids as they are."""
        if self.views.strip() == "stored" and self.noise_share == 0:
            return None
        return ViewMix.parse(self.views, noise=self.noise_share, seed=self.seed)


def collate(samples, device) -> dict[str, torch.Tensor]:
    """Batch ``(grid, index, quat, width, label[, positive weight])`` samples; a sixth
    element (a float) gives the positives of that scene their own weight in the loss."""
    grids = torch.from_numpy(np.stack([s[0] for s in samples])[:, None].copy())
    batch = torch.from_numpy(np.concatenate([np.full(len(s[1]), b, np.int64) for b, s in enumerate(samples)]))
    out = {
        "grid": grids.to(device),
        "batch": batch.to(device),
        "index": torch.from_numpy(np.concatenate([s[1] for s in samples])).to(device),
        "quat": torch.from_numpy(np.concatenate([s[2] for s in samples])).to(device),
        "width": torch.from_numpy(np.concatenate([s[3] for s in samples])).to(device),
        "label": torch.from_numpy(np.concatenate([s[4] for s in samples])).to(device),
    }
    if all(len(s) > 5 for s in samples):
        out["pos_weight"] = torch.from_numpy(
            np.concatenate([np.full(len(s[4]), s[5], np.float32) for s in samples])
        ).to(device)
    return out


def _flip_quat(q: torch.Tensor) -> torch.Tensor:
    """q * (rotation by pi about z): (x, y, z, w) -> (y, -x, w, -z)... as xyzw."""
    x, y, z, w = q.unbind(-1)
    # q * (0, 0, 1, 0): Hamilton product with r = (0, 0, 1, 0) in xyzw
    return torch.stack([y, -x, w, -z], dim=-1)


def scene_loss(
    net: ConvNet,
    b: dict,
    *,
    pos_weight: float,
    width_weight: float,
    channels_last: bool = False,
    bf16: bool = False,
) -> tuple[torch.Tensor, dict]:
    """The training loss of a batch; its positives are weighted by ``b["pos_weight"]`` (per
    label) when the batch has one, else by ``pos_weight``."""
    x = b["grid"]
    if channels_last:
        x = x.contiguous(memory_format=torch.channels_last_3d)
    with torch.autocast(x.device.type, dtype=torch.bfloat16, enabled=bf16):
        f = net.features(x)
        out = net.heads_at(f.contiguous(), b["index"], b["batch"])
    label = b["label"]
    qual = out["qual"].clamp(1e-6, 1 - 1e-6)
    # every term of a positive is weighted, so the loss is exactly the mean loss of a set in
    # which each positive appears pos_weight times (weighting only the BCE would leave the
    # rotation and width terms pos_weight times weaker than in balanced training)
    pw = b["pos_weight"] if "pos_weight" in b else torch.full_like(label, pos_weight)
    w = torch.where(label > 0.5, pw, torch.ones_like(label))
    loss_qual = F.binary_cross_entropy(qual, label, reduction="none")
    q = b["quat"]
    rot = out["rot"]
    l_rot = torch.minimum(1 - (rot * q).sum(-1).abs(), 1 - (rot * _flip_quat(q)).sum(-1).abs())
    l_width = (out["width"] - b["width"]) ** 2
    per = w * (loss_qual + label * (l_rot + width_weight * l_width))
    loss = per.sum() / w.sum()
    return loss, {
        "qual": out["qual"].detach(),
        "label": label.detach(),
        "rot_err": l_rot.detach(),
        "w": w.detach(),
    }


def _metrics(qual: np.ndarray, label: np.ndarray) -> dict[str, Any]:
    m = {}
    for t in (0.5, 0.9):
        pred = qual >= t
        pos = label > 0.5
        tp = float(np.sum(pred & pos))
        m[f"accuracy@{t}"] = float(np.mean(pred == pos)) if len(pos) else math.nan
        m[f"precision@{t}"] = tp / max(float(pred.sum()), 1.0)
        m[f"recall@{t}"] = tp / max(float(pos.sum()), 1.0)
    return m


def _plot(rows: list[dict], path: Path) -> None:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    ep = [r["epoch"] for r in rows]
    fig, ax = plt.subplots(1, 3, figsize=(14, 4))
    ax[0].plot(ep, [r["train_loss"] for r in rows], label="train")
    ax[0].plot(ep, [r["val_loss"] for r in rows], label="validation")
    ax[0].set_xlabel("epoch")
    ax[0].set_ylabel("loss")
    ax[0].legend()
    for key in ("val_accuracy@0.5", "val_precision@0.9", "val_recall@0.9"):
        ax[1].plot(ep, [r[key] for r in rows], label=key.replace("val_", ""))
    ax[1].set_xlabel("epoch")
    ax[1].set_ylim(0, 1)
    ax[1].legend()
    ax[2].plot(ep, [r.get("val_rot_err_deg", math.nan) for r in rows])
    ax[2].set_xlabel("epoch")
    ax[2].set_ylabel("median rotation error of positives (deg)")
    fig.tight_layout()
    fig.savefig(path, dpi=80)
    plt.close(fig)


def train(cfg: TrainConfig, *, command: str = "", log=print) -> dict[str, Any]:
    """Train and write ``cfg.out``; returns the final metrics row."""
    if cfg.threads:
        torch.set_num_threads(cfg.threads)
    device = torch.device(
        "cuda" if (cfg.device == "auto" and torch.cuda.is_available()) or cfg.device == "cuda" else "cpu"
    )
    torch.manual_seed(cfg.seed)
    rng = np.random.default_rng(cfg.seed)
    scenes, dropped = load_scenes_counted(
        cfg.data, max_scenes=cfg.max_scenes, exclude_heldout=cfg.exclude_heldout
    )
    if dropped:
        log(f"train: {dropped} scenes dropped: they hold objects of the held-out split ({SPLIT_FILE.name})")
    if len(scenes) < 2:
        raise DatasetError(f"need at least 2 scenes to train, found {len(scenes)} in {cfg.data}")
    tr, val = split_scenes(scenes, cfg.val_fraction, cfg.seed)
    mix, render_cost = cfg.view_mix(), None
    if mix is not None:
        kw = {"workers": cfg.render_workers, "log": log, "cache": cfg.render_cache}
        tr, render_cost = render_scenes(tr, mix, cfg.render_variants, **kw)
        val, _ = render_scenes(val, mix, 1, **kw)
        val = [replace(sc, grid=sc.renders[0], renders=()) for sc in val]  # validation: the first draw
    n_all, n_pos, pos_weight = class_balance(tr)
    groups = dataset_groups(sc.source for sc in tr) if cfg.balance == "objects" else None
    scales = parse_positive_scale(cfg.positive_scale)
    weights = scale_weights(dataset_weights(tr, cfg.balance, groups), scales)
    pos_weight *= scales.get("*", 1.0)
    net = ConvNet().to(device)
    opt = torch.optim.Adam(net.parameters(), lr=cfg.lr)
    start_epoch = 0
    rows: list[dict] = []
    if cfg.init:
        net.load_state_dict(read_checkpoint(cfg.init)[0])
    if cfg.resume:
        sd, meta = read_checkpoint(cfg.resume)
        net.load_state_dict(sd)
        raw = torch.load(cfg.resume, map_location="cpu", weights_only=True)
        if "optimizer" in raw:
            opt.load_state_dict(raw["optimizer"])
        start_epoch = int(meta.get("epoch", 0))
        rows = list(meta.get("history", []))
    # on a CPU with bf16 instructions, bf16 autocast and channels_last_3d together
    # (bench/bench_train.py); elsewhere bf16 is emulated and far slower (vgn.precision)
    bf16_channels_last = device.type == "cpu" and cpu_precision() == "bf16"
    out = Path(cfg.out)
    log(
        f"train: {len(tr)} scenes ({n_all} labels, {100 * n_pos / max(n_all, 1):.1f} % positive), "
        f"validation: {len(val)} scenes; device {device} ({'bf16' if bf16_channels_last else 'fp32'}); positive weight {pos_weight:.2f} overall"
        + (
            ""
            if cfg.balance == "global"
            else "; per dataset " + ", ".join(f"{Path(k).name} {v:.2f}" for k, v in weights.items())
        )
    )
    for epoch in range(start_epoch, cfg.epochs):
        net.train()
        t0 = time.perf_counter()
        order = rng.permutation(len(tr))
        tot, n_labels = 0.0, 0
        n_steps = -(-len(order) // cfg.batch_size)
        for step, s in enumerate(range(0, len(order), cfg.batch_size)):
            if cfg.schedule == "cosine":
                progress = (epoch + step / n_steps) / cfg.epochs
                for group in opt.param_groups:
                    group["lr"] = cfg.lr * 0.5 * (1.0 + math.cos(math.pi * progress))
            samples: list[tuple] = []
            for i in order[s : s + cfg.batch_size]:
                sc = tr[i]
                grid = sc.renders[int(rng.integers(len(sc.renders)))] if sc.renders else sc.grid
                x = (
                    augment_scene(sc, rng, grid=grid)
                    if cfg.augment
                    else (grid.astype(np.float32), sc.index, sc.quat, sc.width, sc.label)
                )
                samples.append((*x, weights[sc.source]))  # every training scene's dataset has a weight
            samples = [x for x in samples if len(x[1])]
            if not samples:
                continue
            b = collate(samples, device)
            loss, _ = scene_loss(
                net,
                b,
                pos_weight=pos_weight,
                width_weight=cfg.width_weight,
                channels_last=bf16_channels_last,
                bf16=bf16_channels_last,
            )
            opt.zero_grad(set_to_none=True)
            loss.backward()
            opt.step()
            tot += float(loss.detach()) * len(b["label"])
            n_labels += len(b["label"])
        train_s = time.perf_counter() - t0
        row = {
            "epoch": epoch + 1,
            "train_loss": tot / max(n_labels, 1),
            "train_labels_per_s": n_labels / train_s,
            "epoch_s": train_s,
        }
        row.update(
            evaluate(
                net,
                val,
                device,
                pos_weight=weights,
                width_weight=cfg.width_weight,
                bf16_channels_last=bf16_channels_last,
            )
        )
        rows.append(row)
        log(
            f"epoch {epoch + 1}/{cfg.epochs}: train loss {row['train_loss']:.4f}, val loss {row['val_loss']:.4f}, "
            f"val acc@0.5 {row['val_accuracy@0.5']:.3f}, prec@0.9 {row['val_precision@0.9']:.3f}, "
            f"rec@0.9 {row['val_recall@0.9']:.3f}, rot err {row['val_rot_err_deg']:.1f} deg; "
            f"{row['train_labels_per_s']:.0f} labels/s"
        )
        meta = {
            "epoch": epoch + 1,
            "history": rows,
            "training": {
                "data": [str(Path(d).resolve()) for d in cfg.data],
                "command": command,
                "config": asdict(cfg),
                "train_scenes": len(tr),
                "val_scenes": len(val),
                "train_labels": n_all,
                "train_positives": int(n_pos),
                "balance": cfg.balance,
                "positive_scale": cfg.positive_scale,
                "positive_weights": weights,
                "init_sha256": file_sha256(cfg.init) if cfg.init else None,
                "heldout_scenes_dropped": dropped,
                "precision": "bf16" if bf16_channels_last else "fp32",
                "heldout_split": SPLIT_FILE.name if cfg.exclude_heldout else None,
                "views": mix.describe() if mix else "stored",
                "rendering": render_cost,
            },
            "metrics": {k: v for k, v in row.items() if k.startswith("val_")},
        }
        last = out.with_name(out.stem + ".last.pt")
        save_checkpoint(last, net, meta, extra={"optimizer": opt.state_dict()})
        known = [r["val_loss"] for r in rows if not math.isnan(r["val_loss"])]
        if math.isnan(row["val_loss"]) or row["val_loss"] <= min(known) or not out.exists():
            save_checkpoint(out, net, dict(meta, selected="lowest validation loss"))
        _write_log(rows, out)
    return rows[-1] if rows else {}


def _write_log(rows: list[dict], out: Path) -> None:
    keys = list(dict.fromkeys(k for r in rows for k in r))  # rows resumed from older logs may lack a column
    with open(out.with_suffix(".csv"), "w", newline="") as fh:
        w = csv.DictWriter(fh, fieldnames=keys)
        w.writeheader()
        w.writerows(rows)
    _plot(rows, out.with_suffix(".png"))


@torch.no_grad()
def evaluate(
    net: ConvNet,
    scenes: list[Scene],
    device,
    *,
    pos_weight: float | dict[str, float],
    width_weight: float,
    bf16_channels_last: bool = False,
    batch_size: int = 32,
    keep_predictions: bool = False,
) -> dict[str, Any]:
    """Validation loss and metrics; with ``keep_predictions`` also ``"predictions"``: the
    predicted quality and the label of every validation grasp. ``pos_weight``: one weight,
    or one per dataset (:func:`dataset_weights`; a dataset without one gets their mean)."""
    net.eval()
    default = (
        float(np.mean(list(pos_weight.values()))) if isinstance(pos_weight, dict) and pos_weight else 1.0
    )
    quals, labels, rot_errs, tot, wsum = [], [], [], 0.0, 0.0
    for s in range(0, len(scenes), batch_size):
        samples = [
            (
                sc.grid.astype(np.float32),
                sc.index,
                sc.quat,
                sc.width,
                sc.label,
                weight_of(pos_weight, sc, default),
            )
            for sc in scenes[s : s + batch_size]
        ]
        b = collate(samples, device)
        loss, aux = scene_loss(
            net,
            b,
            pos_weight=1.0,
            width_weight=width_weight,
            channels_last=bf16_channels_last,
            bf16=bf16_channels_last,
        )
        w = float(aux["w"].sum())
        tot += float(loss) * w
        wsum += w
        quals.append(aux["qual"].float().cpu().numpy())
        labels.append(aux["label"].cpu().numpy())
        rot_errs.append(aux["rot_err"][aux["label"] > 0.5].float().cpu().numpy())
    if not quals:
        return {
            "val_loss": math.nan,
            "val_rot_err_deg": math.nan,
            **{f"val_{k}": math.nan for k in _metrics(np.zeros(1), np.zeros(1))},
        }
    m = _metrics(np.concatenate(quals), np.concatenate(labels))
    extra = {"predictions": (np.concatenate(quals), np.concatenate(labels))} if keep_predictions else {}
    # the median angle between the predicted and the labelled grasp orientation (the nearer of
    # its two symmetric quaternions) over the positives: 1 - |<q, q'>| = 1 - cos(angle / 2)
    rot = np.concatenate(rot_errs)
    rot_deg = float(np.degrees(2 * np.arccos(np.clip(1 - np.median(rot), -1, 1)))) if len(rot) else math.nan
    return {
        "val_loss": tot / max(wsum, 1e-9),
        "val_rot_err_deg": rot_deg,
        **{f"val_{k}": v for k, v in m.items()},
        **extra,
    }
