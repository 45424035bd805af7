"""Weight files: one trained :class:`~.network.Network` in an .npz file with its metadata.

A weight file holds the arrays V and W and ``metadata``, one JSON string: the format's name
and ``FORMAT_VERSION``, the network's form ("thesis": a :class:`~.network.Network`; "gain": a
:class:`~.gainnet.GainNetwork`, whose W is 3-D; files without the key are "thesis"), the
architecture [n_in, n_hidden, n_out], the bias, when it was written, and what the caller adds
(seed, the training data's hash, the training run's figures). :func:`load_weights` checks
all of it and names the file in every error.
"""

from __future__ import annotations

import datetime
import hashlib
import json
import os
import zipfile
import zlib
from pathlib import Path

import numpy as np

from .errors import SpecError
from .gainnet import GainNetwork
from .network import Network

__all__ = ["FORMAT_NAME", "FORMAT_VERSION", "data_hash", "load_weights", "save_weights"]

FORMAT_VERSION = 1
FORMAT_NAME = "tendon_hand.network"


def data_hash(X, D):
    """sha256 hex digest of training arrays X and D (as float64 C order, shapes included)."""
    h = hashlib.sha256()
    for A in (X, D):
        A = np.ascontiguousarray(A, dtype="<f8")
        h.update(repr(A.shape).encode())
        h.update(A.tobytes())
    return h.hexdigest()


def _json_default(value):
    if isinstance(value, np.generic):
        return value.item()
    if isinstance(value, np.ndarray):
        return value.tolist()
    raise TypeError(f"metadata value {value!r} is not JSON serialisable")


def save_weights(path, net, metadata=None):
    """Write ``net`` to an .npz file: arrays V, W and ``metadata`` (one JSON string).

    The file's metadata is ``metadata`` (e.g. seed, data_hash, and ``TrainResult.metadata()``)
    plus format, format_version, architecture [n_in, n_hidden, n_out], bias and created (UTC,
    ISO 8601, unless given); keys the caller leaves out among seed, data_hash, training_mode,
    cycles and final_E are stored as null. The file is written to a temporary name and moved
    into place, so a failed write never leaves a half file. Returns the full metadata dict.
    """
    path = Path(path)
    gain = isinstance(net, GainNetwork)
    meta = {"seed": None if gain else net.seed, "data_hash": None, "training_mode": None,
            "cycles": None, "final_E": None}
    meta.update(metadata or {})
    for key, value in (("architecture", list(net.shape)), ("bias", True if gain else net.bias),
                       ("form", "gain" if gain else "thesis")):
        if key in meta and meta[key] != value:
            raise ValueError(f"metadata {key}={meta[key]!r} contradicts the network ({value!r})")
        meta[key] = value
    meta["format"] = FORMAT_NAME
    meta["format_version"] = FORMAT_VERSION
    meta.setdefault(
        "created", datetime.datetime.now(datetime.UTC).isoformat(timespec="seconds"))
    text = json.dumps(meta, default=_json_default, sort_keys=True)
    tmp = path.with_name(f".{path.name}.{os.getpid()}.tmp")
    try:
        with open(tmp, "wb") as f:  # a file object: np.savez would append ".npz" to a name
            np.savez(f, V=net.V, W=net.W, metadata=np.array(text))
        os.replace(tmp, path)
    except OSError as error:
        tmp.unlink(missing_ok=True)
        raise SpecError(path, f"cannot write weights file: {error.strerror or error}") from None
    return json.loads(text)


# Everything np.load / NpzFile member access raises for a file that is not a valid npz
# (NotImplementedError: a damaged header sets a flag zipfile does not read, e.g. bit 5).
_LOAD_ERRORS = (OSError, ValueError, EOFError, KeyError, MemoryError, NotImplementedError,
                zipfile.BadZipFile, zlib.error)


def load_weights(path, expect_shape=None):
    """Read a weight file written by ``save_weights``; returns (Network, metadata dict).

    ``expect_shape`` (n_in, n_hidden, n_out) is checked against the file when given. Every
    problem with the file (missing, not an npz, missing arrays, bad metadata, weights that are
    not finite or do not match the metadata or expect_shape) raises SpecError naming the file.
    """
    path = Path(path)
    if not path.is_file():
        raise SpecError(path, "weights file not found" if not path.exists() else "not a file")
    try:
        npz = np.load(path, allow_pickle=False)
        if not isinstance(npz, np.lib.npyio.NpzFile):
            raise SpecError(path, "not an .npz weights file (it holds a single .npy array)")
        with npz:
            missing = [k for k in ("V", "W", "metadata") if k not in npz.files]
            if missing:
                raise SpecError(path, f"missing array(s) {', '.join(missing)}")
            arrays = {k: npz[k] for k in ("V", "W", "metadata")}
    except _LOAD_ERRORS as error:
        raise SpecError(path, f"not a readable .npz weights file ({error})") from None
    meta = _read_metadata(path, arrays["metadata"])
    n_in, n_hidden, n_out = meta["architecture"]
    bias = meta["bias"]
    gain = meta.get("form", "thesis") == "gain"
    if gain and not bias:
        raise SpecError(path, "a gain-form network has bias weights", field="metadata")
    expected = {"V": (n_hidden, n_in + bias),
                "W": (n_out, n_out, n_hidden + 1) if gain else (n_out, n_hidden + bias)}
    weights = {}
    for name, shape in expected.items():
        A = arrays[name]
        if A.dtype.kind not in "fiu":
            raise SpecError(path, f"dtype {A.dtype} is not a real number type", field=name)
        if A.shape != shape:
            raise SpecError(path, f"shape {A.shape} does not match the metadata's architecture "
                            f"{[n_in, n_hidden, n_out]} with bias={bias} (expected {shape})",
                            field=name)
        A = A.astype(np.float64)
        if not np.isfinite(A).all():
            raise SpecError(path, f"{np.count_nonzero(~np.isfinite(A))} weight(s) are NaN or "
                            "infinite", field=name)
        weights[name] = A
    if expect_shape is not None and tuple(expect_shape) != (n_in, n_hidden, n_out):
        raise SpecError(path, f"network shape {(n_in, n_hidden, n_out)} does not match the "
                        f"expected {tuple(expect_shape)}", field="architecture")
    if gain:
        return GainNetwork(weights["V"], weights["W"]), meta
    net = Network.from_weights(weights["V"], weights["W"], bias=bias, seed=meta.get("seed"))
    return net, meta


def _read_metadata(path, arr):
    """Decode and check the metadata array of a weight file."""
    if arr.shape != () or arr.dtype.kind != "U":
        raise SpecError(path, "must be a single string", field="metadata")
    try:
        meta = json.loads(str(arr))
    except ValueError as error:
        raise SpecError(path, f"not valid JSON ({error})", field="metadata") from None
    if not isinstance(meta, dict):
        raise SpecError(path, "must be a JSON object", field="metadata")
    if meta.get("format_version") != FORMAT_VERSION:
        raise SpecError(path, f"unsupported format_version {meta.get('format_version')!r} "
                        f"(this version reads {FORMAT_VERSION})", field="metadata")
    arch = meta.get("architecture")
    if not (isinstance(arch, list) and len(arch) == 3
            and all(type(n) is int and n >= 1 for n in arch)):
        raise SpecError(path, f"architecture must be [n_in, n_hidden, n_out] of positive "
                        f"integers, got {arch!r}", field="metadata")
    if meta.get("form", "thesis") not in ("thesis", "gain"):
        raise SpecError(path, f"form must be thesis or gain, got {meta.get('form')!r}",
                        field="metadata")
    if not isinstance(meta.get("bias"), bool):
        raise SpecError(path, f"bias must be true or false, got {meta.get('bias')!r}",
                        field="metadata")
    return meta
