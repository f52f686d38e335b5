#!/usr/bin/env python3
"""Check that every reference to the documentation resolves.

Two kinds of reference are checked, so that pages can be split, renamed and reorganised
without leaving a dangling pointer behind:

1. Markdown links in the hand-written pages (docs/, README.md, CHANGELOG.md,
   cases/**/*.md outside the generated cases/reference/): a relative link must name an
   existing file, and a `#anchor` must be a heading of the target page (GitHub's slug of
   it) or an explicit `<a id="...">`.
2. Citations in source, scripts, tests, cases and docs: `docs/<page>.md` must exist, and a
   citation of a section, `docs/<page>.md, "Section"` (comma optional), must name text that
   occurs in one of that page's headings or bold paragraph leads (case-insensitive), or an
   explicit anchor of it.

    python3 scripts/check_docs.py [ROOT]

Prints one line per broken reference (file:line: what is wrong) and exits 1 if there is any.
"""
import re
import sys
from pathlib import Path

LINK = re.compile(r"\[[^\]]*\]\(([^)\s]+)\)")
CITATION = re.compile(r"docs/([A-Za-z0-9_./-]+\.md)(?:,?\s*\"([A-Za-z][^\"]*)\")?")
HEADING = re.compile(r"^(#{1,6})\s+(.*?)\s*#*\s*$")
ANCHOR = re.compile(r"<a\s+(?:id|name)=\"([^\"]+)\"")
BOLD_LEAD = re.compile(r"^\s*(?:[-*]\s+)?(?:<a[^>]*></a>)?\*\*([^*]+)\*\*")
SOURCE_SUFFIXES = {".cpp", ".hpp", ".h", ".py", ".sh", ".toml", ".txt", ".md", ".cmake", ""}
SOURCE_DIRS = ["bench", "cases", "continuum", "coupling", "dem", "docs", "geometry", "python",
               "scripts", "tests", ".ci"]
SKIP_PARTS = {"reference", "build", "out", "__pycache__", ".git"}


def slug(heading):
    """GitHub's anchor for a heading: lower case, punctuation dropped, spaces to hyphens."""
    text = re.sub(r"<[^>]+>", "", heading)          # inline HTML such as <a id=...>
    text = re.sub(r"`([^`]*)`", r"\1", text)
    text = re.sub(r"\[([^\]]*)\]\([^)]*\)", r"\1", text)
    text = text.strip().lower()
    text = re.sub(r"[^\w\- ]", "", text, flags=re.UNICODE)
    return text.replace(" ", "-")


class Page:
    def __init__(self, path):
        self.headings, self.leads, self.anchors = [], [], set()
        counts = {}
        in_fence = False
        for line in path.read_text(encoding="utf-8").splitlines():
            if line.lstrip().startswith("```"):
                in_fence = not in_fence
                continue
            if in_fence:
                continue
            self.anchors.update(ANCHOR.findall(line))
            lead = BOLD_LEAD.match(line)
            if lead:
                self.leads.append(lead.group(1))
            m = HEADING.match(line)
            if m:
                self.headings.append(m.group(2))
                s = slug(m.group(2))
                n = counts.get(s, 0)
                counts[s] = n + 1
                self.anchors.add(s if n == 0 else f"{s}-{n}")

    def has_section(self, text):
        t = text.lower()
        return any(t in h.lower() for h in self.headings + self.leads) or slug(text) in self.anchors


def hand_written_pages(root):
    pages = list((root / "docs").glob("**/*.md"))
    pages += [root / "README.md", root / "CHANGELOG.md"]
    pages += [p for p in (root / "cases").glob("**/*.md") if "reference" not in p.parts]
    return [p for p in pages if p.is_file()]


def source_files(root):
    for d in SOURCE_DIRS:
        base = root / d
        if not base.exists():
            continue
        for p in base.rglob("*"):
            if p.is_file() and p.suffix in SOURCE_SUFFIXES and \
                    not SKIP_PARTS.intersection(p.relative_to(root).parts[:-1]):
                yield p
    for p in (root / "README.md", root / "CHANGELOG.md", root / "CMakeLists.txt"):
        if p.is_file():
            yield p


def check(root):
    root = Path(root).resolve()
    cache = {}

    def page(path):
        if path not in cache:
            cache[path] = Page(path)
        return cache[path]

    problems = []
    for md in hand_written_pages(root):
        in_fence = False
        for n, line in enumerate(md.read_text(encoding="utf-8").splitlines(), 1):
            if line.lstrip().startswith("```"):
                in_fence = not in_fence
            if in_fence:
                continue
            for target in LINK.findall(line):
                if re.match(r"[a-z]+:", target):
                    continue  # http:, https:, mailto:
                file_part, _, anchor = target.partition("#")
                dest = (md.parent / file_part).resolve() if file_part else md
                where = f"{md.relative_to(root)}:{n}"
                if not dest.exists():
                    problems.append(f"{where}: link to {target}: no such file")
                elif anchor and dest.suffix == ".md" and anchor not in page(dest).anchors:
                    problems.append(f"{where}: link to {target}: no heading or anchor "
                                    f"'{anchor}' in {dest.relative_to(root)}")
    for src in source_files(root):
        try:
            lines = src.read_text(encoding="utf-8").splitlines()
        except UnicodeDecodeError:
            continue
        for n, line in enumerate(lines, 1):
            for name, section in CITATION.findall(line):
                dest = root / "docs" / name
                where = f"{src.relative_to(root)}:{n}"
                if not dest.is_file():
                    problems.append(f"{where}: cites docs/{name}: no such page")
                elif section and not page(dest).has_section(section):
                    problems.append(f"{where}: cites docs/{name}, \"{section}\": no heading "
                                    f"or bold lead of that page contains it")
    return problems


def main(argv):
    root = argv[1] if len(argv) > 1 else Path(__file__).resolve().parent.parent
    problems = check(root)
    for p in problems:
        print(p)
    print(f"check_docs: {len(problems)} broken reference(s)", file=sys.stderr)
    return 1 if problems else 0


if __name__ == "__main__":
    sys.exit(main(sys.argv))
