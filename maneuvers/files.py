"""Result files written atomically: a temporary sibling `.<name>.tmp-<random>`, then one rename, so a reader (or a
resumed sweep) never meets a half-written file.

Parquet (traces, sweep summaries) uses the project's settings: zstd, no dictionary encoding, byte-stream split on
the floating-point columns (it halves float32 traces; design.md).
"""
import os
import uuid
from pathlib import Path


def _tmp(path):
    return path.with_name(f".{path.name}.tmp-{uuid.uuid4().hex[:8]}")


def write_text(path, text):
    path = Path(path)
    tmp = _tmp(path)
    tmp.write_text(text)
    os.replace(tmp, path)


def write_parquet(path, table):
    import pyarrow as pa
    import pyarrow.parquet as pq
    path = Path(path)
    floats = [f.name for f in table.schema if pa.types.is_floating(f.type)]
    tmp = _tmp(path)
    pq.write_table(table, tmp, compression="zstd", use_dictionary=False, use_byte_stream_split=floats or False)
    os.replace(tmp, path)
