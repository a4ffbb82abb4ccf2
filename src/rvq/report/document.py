"""A small document model rendered to Markdown and HTML, for ``rvq reproduce``'s report.

Blocks are plain tuples so the report reads as data: ("h1"/"h2"/"h3", text), ("p", text),
("table", header, rows), ("img", relative_path, caption), ("pre", text),
("summary", text): a line of the summary printed on the terminal, not part of the page, and
("banner", text): a notice that heads both, boxed on the page and the terminal's first line.
The HTML page carries its images inside it as data URIs, so ``report.html`` alone is the
whole report (mailed, attached, moved); the Markdown links the files beside it.
"""

from __future__ import annotations

import base64
import html
from collections.abc import Sequence
from pathlib import Path
from typing import Any

import numpy as np

from rvq.stats import MIN_INTERVAL_SEEDS, bootstrap_ci, iqm

Block = tuple


def describe(values: Sequence[float | None], *, seed: int = 0) -> dict[str, Any]:
    """Median, IQM and a 95% bootstrap CI of the IQM over the finite values (failed seeds excluded);
    the CI only from ``MIN_INTERVAL_SEEDS`` values up (rvq.stats.bootstrap says why)."""
    arr = np.array([v for v in values if v is not None and np.isfinite(v)], dtype=np.float64)
    if arr.size == 0:
        return {"n": 0, "median": None, "iqm": None, "ci": None}
    out: dict[str, Any] = {"n": int(arr.size), "median": float(np.median(arr)), "iqm": float(iqm(arr)), "ci": None}
    if arr.size >= MIN_INTERVAL_SEEDS:
        _, low, high = bootstrap_ci(arr, iqm, rng=np.random.default_rng(seed), n_resamples=2000)
        out["ci"] = (float(low), float(high))
    return out


def fmt_stat(d: dict[str, Any], digits: int = 1) -> str:
    if not d or d.get("n", 0) == 0:
        return "-"
    ci = d.get("ci")
    ci_text = f" [{ci[0]:.{digits}f}, {ci[1]:.{digits}f}]" if ci else ""
    return f"{d['median']:.{digits}f} / {d['iqm']:.{digits}f}{ci_text}"


def to_markdown(blocks: list[Block]) -> str:
    out: list[str] = []
    for block in blocks:
        kind = block[0]
        if kind in ("h1", "h2", "h3"):
            out.append("#" * int(kind[1]) + " " + block[1])
        elif kind == "banner":
            out.append(f"> **{block[1]}**")
        elif kind == "p":
            out.append(block[1])
        elif kind == "pre":
            out.append("```\n" + block[1].rstrip("\n") + "\n```")
        elif kind == "table":
            header, rows = block[1], block[2]
            out.append("| " + " | ".join(header) + " |\n|" + "---|" * len(header))
            out[-1] += "".join("\n| " + " | ".join(str(c) for c in row) + " |" for row in rows)
        elif kind == "img":
            out.append(f"![{block[2]}]({block[1]})\n\n*{block[2]}*")
    return "\n\n".join(out) + "\n"


def _inline(text: str) -> str:
    # the Markdown we write uses only **bold** and `code`; render those two
    escaped = html.escape(text)
    parts = escaped.split("**")
    escaped = "".join(f"<b>{p}</b>" if i % 2 else p for i, p in enumerate(parts))
    parts = escaped.split("`")
    return "".join(f"<code>{p}</code>" if i % 2 else p for i, p in enumerate(parts))


IMAGE_TYPES = {".png": "image/png", ".gif": "image/gif", ".jpg": "image/jpeg", ".jpeg": "image/jpeg",
               ".svg": "image/svg+xml"}


def data_uri(path: Path) -> str:
    """The file as a ``data:`` URI, typed by its suffix."""
    kind = IMAGE_TYPES.get(path.suffix.lower())
    if kind is None:
        raise ValueError(f"{path}: not an image the report embeds ({', '.join(IMAGE_TYPES)})")
    return f"data:{kind};base64,{base64.b64encode(path.read_bytes()).decode('ascii')}"


def to_html(blocks: list[Block], title: str, root: Path | None = None) -> str:
    """The page; with ``root`` (the folder the images' paths are relative to) every image is embedded."""
    body: list[str] = []
    for block in blocks:
        kind = block[0]
        if kind in ("h1", "h2", "h3"):
            body.append(f"<{kind}>{_inline(block[1])}</{kind}>")
        elif kind == "banner":
            body.append(f'<div class="banner">{_inline(block[1])}</div>')
        elif kind == "p":
            body.append(f"<p>{_inline(block[1])}</p>")
        elif kind == "pre":
            body.append(f"<pre>{html.escape(block[1])}</pre>")
        elif kind == "table":
            head = "".join(f"<th>{_inline(h)}</th>" for h in block[1])
            rows = "".join("<tr>" + "".join(f"<td>{_inline(str(c))}</td>" for c in row) + "</tr>" for row in block[2])
            body.append(f"<table><thead><tr>{head}</tr></thead><tbody>{rows}</tbody></table>")
        elif kind == "img":
            src = data_uri(root / block[1]) if root is not None else block[1]
            body.append(f'<figure><img src="{html.escape(src)}" alt="{html.escape(block[2])}">'
                        f"<figcaption>{_inline(block[2])}</figcaption></figure>")
    style = ("body{font-family:sans-serif;max-width:1100px;margin:2em auto;line-height:1.45}"
             "table{border-collapse:collapse;margin:1em 0}td,th{border:1px solid #bbb;padding:3px 8px;font-size:90%}"
             "th{background:#eee}img{max-width:100%}figcaption{font-size:85%;color:#555}code{background:#f3f3f3}"
             ".banner{border:2px solid #c98a00;background:#fff4d6;padding:.6em 1em;margin:1em 0;font-weight:bold}")
    return (f"<!doctype html><html><head><meta charset='utf-8'><title>{html.escape(title)}</title>"
            f"<style>{style}</style></head><body>{''.join(body)}</body></html>\n")


def summary_lines(blocks: list[Block]) -> list[str]:
    """The terminal's summary: the banners' texts first, then the ("summary", text) blocks', in order."""
    return [block[1] for block in blocks if block[0] == "banner"] + [block[1] for block in blocks
                                                                    if block[0] == "summary"]


def write_report(out: Path, blocks: list[Block], title: str) -> tuple[Path, Path]:
    md, page = out / "report.md", out / "report.html"
    md.write_text(to_markdown(blocks))
    page.write_text(to_html(blocks, title, root=out))
    return md, page
