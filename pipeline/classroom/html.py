"""Self-contained HTML pieces for the report and the feedback pages (no CDN, no external files).

Images and videos are embedded as base64 ``data:`` URIs so a page opens offline; the
benchmark notes (Markdown: headings, paragraphs, pipe tables) are converted
here because the project has no Markdown dependency.
"""

from __future__ import annotations

import base64
import hashlib
import html
import math
import re
import unicodedata
from collections import Counter
from pathlib import Path

STYLE = """
body { font-family: system-ui, sans-serif; margin: 1.5em auto; max-width: 1200px; color: #222; padding: 0 1em; }
h1 { border-bottom: 2px solid #b3001b; padding-bottom: .2em; }
h2 { margin-top: 2em; border-bottom: 1px solid #ccc; }
table { border-collapse: collapse; margin: .6em 0; font-size: 90%; display: block; overflow-x: auto; max-width: 100%; }
th, td { border: 1px solid #ccc; padding: .25em .6em; text-align: right; }
th { background: #f3f3f3; } td:first-child, th:first-child { text-align: left; }
.fail, .warn { color: #b3001b; } .pass { color: #1a7f37; } td > .warn { display: block; text-align: left; }
figure { display: inline-block; margin: .4em; vertical-align: top; }
figure img, figure video { max-width: 560px; max-height: 640px; border: 1px solid #ddd; }
figcaption { font-size: 85%; color: #555; }
.scene { border: 1px solid #ddd; border-radius: 6px; padding: .4em 1em; margin: 1em 0; }
nav a { margin-right: .8em; }
"""


def safe_name(text: str, digits: int = 6) -> str:
    """A file-name-safe form of ``text``: its ascii slug (lower case, at most 40 characters) plus the first
    ``digits`` hex digits of its SHA-256 (unique in a set of texts only with :func:`safe_names`)."""
    ascii_name = unicodedata.normalize("NFKD", text).encode("ascii", "ignore").decode()
    slug = re.sub(r"[^A-Za-z0-9]+", "-", ascii_name).strip("-").lower()[:40]
    tag = hashlib.sha256(text.encode("utf-8")).hexdigest()[:digits]
    return f"{slug}-{tag}" if slug else tag


def safe_names(texts) -> dict[str, str]:
    """One :func:`safe_name` per distinct text, one-to-one: texts whose 6-digit names coincide (the slug
    and 6 hex digits alike, as "annA +smITh." and "anNa .sMith?" do) carry the whole SHA-256 instead."""
    texts = list(dict.fromkeys(texts))
    short = {t: safe_name(t) for t in texts}
    taken = Counter(short.values())
    return {t: safe_name(t, 64) if taken[name] > 1 else name for t, name in short.items()}


def esc(x) -> str:
    return html.escape(str(x), quote=True)


def fmt(x, digits: int = 4) -> str:
    """A number with ``digits`` significant digits; an empty cell for None/NaN."""
    if x is None or (isinstance(x, float) and not math.isfinite(x)):
        return ""
    if isinstance(x, bool):
        return str(x)
    if isinstance(x, (int, float)):
        return f"{x:.{digits}g}"
    return esc(x)


def data_uri(path: str | Path) -> str:
    """The PNG/JPEG/SVG image or MP4 video at ``path`` as a ``data:`` URI."""
    path = Path(path)
    mime = {
        ".png": "image/png",
        ".jpg": "image/jpeg",
        ".jpeg": "image/jpeg",
        ".svg": "image/svg+xml",
        ".mp4": "video/mp4",
    }
    return f"data:{mime.get(path.suffix.lower(), 'application/octet-stream')};base64," + base64.b64encode(
        path.read_bytes()
    ).decode("ascii")


def images(folder: str | Path, suffix: str = ".png") -> list[Path]:
    """The PNGs (or other ``suffix``) of ``folder``, in name order, without the hidden temporaries (``.name.*``)
    a killed writer leaves."""
    return sorted(p for p in Path(folder).glob(f"*{suffix}") if not p.name.startswith("."))


def figure(path: str | Path, caption: str | None = None) -> str:
    """An embedded image; nothing for a missing or empty file (a killed writer's leftover)."""
    path = Path(path)
    if not path.is_file() or path.stat().st_size == 0:
        return ""
    cap = esc(caption or path.name)
    return f'<figure><img src="{data_uri(path)}" alt="{cap}"><figcaption>{cap}</figcaption></figure>'


def video(path: str | Path, caption: str | None = None) -> str:
    """An embedded MP4 video (controls, looped, muted); nothing for a missing or empty file."""
    path = Path(path)
    if not path.is_file() or path.stat().st_size == 0:
        return ""
    cap = esc(caption or path.name)
    return (
        f'<figure><video src="{data_uri(path)}" controls loop muted playsinline title="{cap}"></video>'
        f"<figcaption>{cap}</figcaption></figure>"
    )


def table(header: list[str], rows: list[list[str]], raw: bool = True) -> str:
    """An HTML table; cells are inserted as given (already escaped/formatted) when ``raw``."""
    cell = (lambda c: c) if raw else esc
    head = "".join(f"<th>{esc(h)}</th>" for h in header)
    body = "".join("<tr>" + "".join(f"<td>{cell(c)}</td>" for c in r) + "</tr>" for r in rows)
    return f"<table><thead><tr>{head}</tr></thead><tbody>{body}</tbody></table>"


def _inline(text: str) -> str:
    s = esc(text)
    s = re.sub(r"`([^`]+)`", r"<code>\1</code>", s)
    return re.sub(r"\*\*([^*]+)\*\*", r"<b>\1</b>", s)


def markdown(text: str) -> str:
    """Headings, paragraphs, bullet lists and pipe tables of a Markdown note as HTML."""
    out: list[str] = []
    lines = text.splitlines()
    i = 0
    while i < len(lines):
        line = lines[i].rstrip()
        if not line.strip():
            i += 1
        elif m := re.match(r"^(#{1,6})\s+(.*)", line):
            level = min(len(m.group(1)) + 2, 6)  # nested below the report's own h2
            out.append(f"<h{level}>{_inline(m.group(2))}</h{level}>")
            i += 1
        elif line.lstrip().startswith("|"):
            block = []
            while i < len(lines) and lines[i].lstrip().startswith("|"):
                block.append([c.strip() for c in lines[i].strip().strip("|").split("|")])
                i += 1
            body = [r for r in block[1:] if not all(re.fullmatch(r":?-+:?", c) for c in r)]
            out.append(table(block[0], [[_inline(c) for c in r] for r in body]))
        elif re.match(r"^\s*[-*]\s+", line):
            items = []
            while i < len(lines) and (m := re.match(r"^\s*[-*]\s+(.*)", lines[i])):
                items.append(f"<li>{_inline(m.group(1))}</li>")
                i += 1
            out.append("<ul>" + "".join(items) + "</ul>")
        else:
            para = []
            while i < len(lines) and lines[i].strip() and not re.match(r"^(#|\||\s*[-*]\s)", lines[i].lstrip()):
                para.append(lines[i].strip())
                i += 1
            out.append(f"<p>{_inline(' '.join(para))}</p>")
    return "\n".join(out)


def page(title: str, body: str) -> str:
    return (
        f'<!DOCTYPE html>\n<html lang="en"><head><meta charset="utf-8"><title>{esc(title)}</title>'
        f"<style>{STYLE}</style></head><body>\n{body}\n</body></html>\n"
    )
