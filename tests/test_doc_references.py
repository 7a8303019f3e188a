"""The documentation cites only what a clone of the project has.

docs/model.md is the reference the docs, configurations and code cite, by
its section numbers (``docs/model.md §13``) or titles (``docs/model.md,
"Growth against confinement"``). Each citation must name a section that
exists; each file path the docs, the README and the configurations name
must exist; each Markdown link must resolve; and no text cites the
specification's MODEL.md, which users do not have.
"""
import re
from pathlib import Path

import pytest

REPO = Path(__file__).resolve().parent.parent
MODEL = REPO / "docs" / "model.md"

#: the texts users read (the docs, the README, the configurations) and the
#: code that cites the model
READ = sorted([REPO / "README.md", *(REPO / "docs").glob("*.md"), REPO / "docs" / "dem2d.1",
               *(REPO / "configs").rglob("*.ini"), REPO / "bench" / "README.md",
               *(REPO / "configs" / "campaigns").glob("*.mk"), REPO / "configs" / "campaigns" / "Makefile",
               REPO / "configs" / "campaigns" / "Snakefile", REPO / "Makefile"])
CODE = sorted([*(REPO / "analysis").rglob("*.py"), *(REPO / "src").rglob("*.[ch]"),
               *(REPO / "include").rglob("*.h"), *(REPO / "bench").glob("*.py"), *(REPO / "tests").rglob("*.py"),
               *(REPO / "tests" / "c").glob("*.c")])


def sections():
    """{number: title} of docs/model.md's numbered headings."""
    out = {}
    for m in re.finditer(r"^#{2,3} (\d+(?:\.\d+)?)\.? (.+)$", MODEL.read_text(encoding="utf-8"), flags=re.M):
        out[m.group(1)] = m.group(2).strip()
    return out


def flat(path):
    """The file's text with line breaks and the comment marks that begin
    lines (INI ';', C ' * ', Python '#', man '\\-') folded into spaces, so
    that a citation broken over two lines reads whole."""
    text = path.read_text(encoding="utf-8")
    text = re.sub(r"\n\s*(?:;+|#+|\*+|//+)?\s*", " ", text)
    return text.replace("\\-", "-")


def rel(p):
    return p.relative_to(REPO)


def test_model_md_is_numbered():
    secs = sections()
    tops = [k for k in secs if "." not in k]
    assert tops == [str(i) for i in range(1, len(tops) + 1)], tops
    assert secs["13"].startswith("Growth, splitting and decay")


@pytest.mark.parametrize("path", READ + CODE, ids=lambda p: str(rel(p)))
def test_no_model_md_of_the_specification(path):
    text = path.read_text(encoding="utf-8")
    if path.name == "test_doc_references.py":
        return
    assert "MODEL.md" not in text, f"{rel(path)} cites MODEL.md, which a clone does not have: cite docs/model.md"


@pytest.mark.parametrize("path", READ + CODE, ids=lambda p: str(rel(p)))
def test_cited_sections_exist(path):
    secs = sections()
    titles = list(secs.values())
    if path.name == "test_doc_references.py":
        return
    text = flat(path)
    bad = []
    # by number: "model.md §13", "model.md §2 and §4", and inside model.md a bare "§7"
    if path == MODEL:
        numbers = re.findall(r"§(\d+(?:\.\d+)?)", text)
    else:
        numbers = [n for chain in re.findall(r"model\.md,? ((?:§\d+(?:\.\d+)?(?:,? (?:and |to )?)?)+)", text)
                   for n in re.findall(r"§(\d+(?:\.\d+)?)", chain)]
    bad += [f"§{n}" for n in numbers if n.rstrip(".") not in secs]
    # by title: model.md, "Title" (a heading that begins so)
    for t in re.findall(r"model\.md,? \"([^\"]+)\"", text):
        t = t.strip().rstrip(",.;")
        if not any(h.startswith(t) for h in titles):
            bad.append(repr(t))
    assert not bad, f"{rel(path)} cites sections docs/model.md does not have: {bad}"


#: a path in a text: under one of the project's folders, with an extension
PATH = re.compile(r"(?<![\w/.<{$-])((?:docs|configs|tests|bench|analysis|src|include)/[\w./+-]*\w\.(?:md|ini|csv|py|c|h|txt|1|html|toml))\b")


@pytest.mark.parametrize("path", READ, ids=lambda p: str(rel(p)))
def test_cited_files_exist(path):
    text = path.read_text(encoding="utf-8")
    # what a command is told to write (--output FILE, -o FILE, > FILE) is made by it
    missing = sorted({m.group(1) for m in PATH.finditer(text) if not (REPO / m.group(1)).exists()
                      and not re.search(r"(--output|-o|>)\s*$", text[max(0, m.start() - 12):m.start()])})
    assert not missing, f"{rel(path)} names files the project does not have: {missing}"


@pytest.mark.parametrize("path", [p for p in READ if p.suffix == ".md"], ids=lambda p: str(rel(p)))
def test_markdown_links_resolve(path):
    text = path.read_text(encoding="utf-8")
    missing = []
    for target in re.findall(r"\]\(([^)\s]+)\)", text):
        if re.match(r"[a-z]+://|mailto:|#", target):
            continue
        if not (path.parent / target.split("#")[0]).exists():
            missing.append(target)
    assert not missing, f"{rel(path)} links to what does not exist: {missing}"


def test_model_md_promises_nothing_built_since():
    """Stale lines of round three: growth was "not built yet" and a key
    "will bound" it, both long after they were."""
    text = flat(MODEL)
    assert not re.search(r"growth rule \([^)]*not built yet\)", text)
    for stale in ("will bound that", "The growth part of the paper's issues",
                  "configurations use `kn = 1000 sigma'_max` (N/m for sigma' in Pa, unit thickness): 1e9"):
        assert stale not in text


def test_model_md_states_the_shipped_hydrate_grain_kn():
    """§5 says which kn the shipped pore runs give the hydrate-grain pair;
    it must be the one they give."""
    text = flat(MODEL)
    for name in ("hydrate_sand.ini", "hydrate_silt.ini"):
        ini = (REPO / "configs" / "paper" / name).read_text()
        kn = re.search(r"^\[pair\.quartz\.hydrate\]\n(?:[;].*\n)*kn = (\S+)$", ini, flags=re.M).group(1)
        assert f"use `kn = {kn}` N/m" in text, (name, kn)


def test_figure_10_counts_match_the_generated_results():
    """The block sizes' disk counts in docs/reproduction.md are those of
    docs/paper_results.md (which `make paper` writes)."""
    results = (REPO / "docs" / "paper_results.md").read_text()
    table = results.split("## 3.2", 1)[1].split("##", 1)[0]
    counts = [int(m) for m in re.findall(r"^\| [\d.]+ \| (\d+) \|", table, flags=re.M)]
    row = next(line for line in (REPO / "docs" / "reproduction.md").read_text().splitlines()
               if line.startswith("| figure 10:"))
    assert [int(n) for n in re.findall(r"(\d+) disks [\d.]+ ±", row)] == counts
