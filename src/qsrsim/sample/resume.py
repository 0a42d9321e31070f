"""What a dataset run resumes from: its identity and its part folder.

A dataset's metadata (:func:`run_meta`) hold the identity of the run that
labelled it (:data:`IDENTITY`: the scene's input digest, the region, the
sampler, the seed, the vocabulary, the label aspects, the constants and
qsrsim's version); a run resumes only a dataset or a part folder of its
own identity (:func:`same_run`), else it stops with one line.  While a run
is going its rows are in ``DATA.parquet.parts/`` (:func:`parts_dir`):
part files, each with its content hash and the run's metadata, and
``manifest.json``, the run's metadata.  A part file or a manifest that
is damaged is not trusted: a part is labelled again, and for a manifest
each part file's own metadata is checked instead; each gives one
:class:`~qsrsim.core.errors.CacheWarning` line.
"""

from __future__ import annotations

import json
from pathlib import Path

import pyarrow as pa

from qsrsim import __version__
from qsrsim.core.errors import InputError, warn_cache, why
from qsrsim.core.params import SAMPLER_VERSION, UNIT_SCALE
from qsrsim.describe.vocabulary import vocabulary_hash
from qsrsim.sample.dataset import META_KEY, read_meta, read_verified
from qsrsim.sample.limits import Limits, clutter_edges
from qsrsim.world.scene import Scene
from qsrsim.world.touchdown import outline_edges

#: the metadata keys that must match for a run to resume a dataset or parts
IDENTITY = ("scene_hash", "region", "sampler", "seed", "vocabulary_hash", "label_aspects",
            "consts", "version")


def parts_dir(out: Path) -> Path:
    """The folder of ``out``'s part files while its run is unfinished."""
    return out.with_name(out.name + ".parts")


def run_meta(scene: Scene, n: int, seed: int, limits: Limits) -> dict:
    """The metadata of a dataset of ``scene``: its identity (scene, seed,
    vocabulary, sampler, version, ...), the limits, and what the safe
    default's touchdown features and the domain randomisation need."""
    return {"scene": scene.name, "scene_path": str(scene.path), "scene_hash": scene.digest,
            "vocabulary_hash": vocabulary_hash(), "seed": seed, "n": n,
            "version": __version__, "action": scene.action,
            "object1": scene.object1.name, "object2": scene.object2.name,
            "label_aspects": list(scene.label_aspects), "limits": limits.as_dict(),
            "consts": scene.consts, "sampler": SAMPLER_VERSION,
            **({"touchdown": _touchdown_meta(scene, limits)}
               if limits.surface_height is not None and scene.physics.gravity < 0 else {}),
            **({"uncertainty": scene.uncertainty.as_dict()} if scene.uncertainty else {})}


def _touchdown_meta(scene: Scene, limits: Limits) -> dict:
    """What the safe default's touchdown features need: object2's surface
    height and the gravity, the half-planes of the surface's outline and,
    with the outline, per clutter body the half-planes of its footprint
    (key ``clutter``, only when the scene has clutter with footprints).

    The content hash of a dataset covers its values only, so the keys
    stored here do not change it."""
    out = {"height": limits.surface_height,
           "gravity": int(round(abs(scene.physics.gravity) * UNIT_SCALE))}
    if limits.surface_outline is not None and len(limits.surface_outline) >= 3:
        out["edges"] = outline_edges(limits.surface_outline).tolist()
        clutter = clutter_edges(scene) if getattr(scene, "clutter", ()) else []
        if clutter:
            out["clutter"] = clutter
    return out


def same_run(old: dict, new: dict, where: Path) -> None:
    """InputError when ``old`` (what ``where`` holds) is not a run of the
    identity of ``new`` (:data:`IDENTITY`)."""
    for key in IDENTITY:
        if old.get(key) != new.get(key):
            what = {"scene_hash": "another scene (or an edited scene file)",
                    "seed": f"seed {old.get('seed')}", "vocabulary_hash": "another vocabulary",
                    "label_aspects": f"label aspects {old.get('label_aspects')}",
                    "consts": f"constants {old.get('consts')}",
                    "sampler": f"sampler version {old.get('sampler', 1)}",
                    "region": (f"releases drawn for region {old.get('region')}"
                               if old.get("region") else "releases drawn over the limits"),
                    "version": f"qsrsim {old.get('version') or 'of an unknown version'}",
                    }[key]
            raise InputError(f"{where}: holds a run of {what}; refusing to mix it with "
                             f"this one (use another output, or --fresh to start over)")


def manifest_identity(parts: Path) -> dict | None:
    """The run's metadata that ``parts/manifest.json`` records; None when
    there is none, and None with one warning when it is damaged (not
    readable, not JSON, not a table)."""
    manifest = parts / "manifest.json"
    try:
        meta = json.loads(manifest.read_bytes())
    except FileNotFoundError:
        return None
    except (OSError, ValueError, RecursionError) as exc:
        reason = why(exc)
    else:
        if isinstance(meta, dict):
            return meta
        reason = "not a JSON table"
    warn_cache(manifest, f"damaged ({reason})",
               "not trusted: each part file's own metadata is checked instead")
    return None


def _part_meta(table: pa.Table) -> dict | None:
    """The run's metadata a part file was written with (None: none readable)."""
    try:
        meta = json.loads((table.schema.metadata or {})[META_KEY])
    except (KeyError, ValueError, RecursionError):
        return None
    return meta if isinstance(meta, dict) else None


def read_parts(parts: Path, meta: dict | None = None) -> list[pa.Table]:
    """The verified part files of ``parts``.  A damaged one is removed (its
    instances are labelled again), with one warning.  With ``meta`` (the
    manifest could not vouch for the parts) each part's own metadata must
    be a run of ``meta``'s identity (InputError naming the part when not)."""
    tables = []
    for f in sorted(parts.glob("part-*.parquet")):
        try:
            table = read_verified(f)
            own = _part_meta(table) if meta is not None else {}
            if own is None:
                raise InputError(f"{f}: no readable metadata")
        except InputError as exc:
            warn_cache(f, f"damaged ({why(exc).removeprefix(f'{f}: ')})",
                       "its instances are labelled again")
            f.unlink()              # e.g. a part cut short by a kill
            continue
        if meta is not None:
            same_run(own, meta, f)
        tables.append(table)
    return tables


def parts_identity(parts: Path) -> dict | None:
    """The identity of the run a part folder holds: its manifest's, or, when
    that is missing or damaged, the first readable part file's metadata;
    None when neither says."""
    meta = manifest_identity(parts)
    if meta is not None:
        return meta
    for f in sorted(parts.glob("part-*.parquet")):
        try:
            own = _part_meta(read_verified(f))
        except InputError:
            continue
        if own is not None:
            return own
    return None


def dataset_version(out: Path) -> str | None:
    """The qsrsim version that labelled the dataset ``out`` or the
    unfinished run in its part folder ("" when they record none; None when
    there is neither or it cannot be read)."""
    try:
        if out.exists():
            meta = read_meta(out)
        elif parts_dir(out).exists():
            meta = parts_identity(parts_dir(out))
        else:
            return None
    except (InputError, OSError, ValueError):
        return None
    return str(meta.get("version") or "") if isinstance(meta, dict) else None
