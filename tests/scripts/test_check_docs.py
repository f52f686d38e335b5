#!/usr/bin/env python3
"""Tests of scripts/check_docs.py: every kind of broken reference is reported, valid ones are not."""
import importlib.util
import sys
import tempfile
import unittest
from pathlib import Path

ROOT = Path(sys.argv[1]) if len(sys.argv) > 1 else Path(__file__).resolve().parents[2]
spec = importlib.util.spec_from_file_location("check_docs", ROOT / "scripts" / "check_docs.py")
cd = importlib.util.module_from_spec(spec)
spec.loader.exec_module(cd)


DOCS = "doc" + "s/"


class CheckDocs(unittest.TestCase):
    def tree(self, files):
        """Files of a small repository; DOCS/ stands for docs/ so that this file's own fixtures
        are not citations the repository's docs.references test would check."""
        tmp = tempfile.TemporaryDirectory()
        self.addCleanup(tmp.cleanup)
        root = Path(tmp.name)
        for name, text in files.items():
            name, text = name.replace("DOCS/", DOCS), text.replace("DOCS/", DOCS)
            (root / name).parent.mkdir(parents=True, exist_ok=True)
            (root / name).write_text(text)
        return root

    PAGE = ("# Page\n\n## The calibrated wall (W1)\n\n* **steady state** (run_to_steady): ...\n\n"
            "<a id=\"random-bases\"></a>text\n\n```\n## not a heading\n```\n")

    def test_valid_references_pass(self):
        root = self.tree({
            "DOCS/page.md": self.PAGE,
            "DOCS/other.md": "[a](page.md) [b](page.md#the-calibrated-wall-w1) [c](#top)\n\n# Top\n"
                             "[d](page.md#random-bases) [e](https://example.org/x.md)\n",
            "dem/x.cpp": '// DOCS/page.md, "The calibrated wall" and DOCS/page.md "steady state"\n'
                         '// DOCS/page.md, "Random bases" and DOCS/page.md alone\n',
        })
        self.assertEqual(cd.check(root), [])

    def test_each_broken_reference_is_reported(self):
        root = self.tree({
            "DOCS/page.md": self.PAGE,
            "DOCS/other.md": "[a](missing.md) [b](page.md#no-such-heading) [c](page.md#not-a-heading)\n",
            "dem/x.cpp": '// DOCS/gone.md and DOCS/page.md, "Branches and their stability"\n',
        })
        problems = cd.check(root)
        self.assertEqual(len(problems), 5, problems)
        text = "\n".join(problems)
        self.assertIn("missing.md: no such file", text)
        self.assertIn("no heading or anchor 'no-such-heading'", text)
        self.assertIn("no heading or anchor 'not-a-heading'", text)  # inside a code fence
        self.assertIn("gone.md: no such page", text)
        self.assertIn('"Branches and their stability"', text)

    def test_github_slugs(self):
        self.assertEqual(cd.slug("The calibrated wall (`base_condition = \"calibrated_wall\"`)"),
                         "the-calibrated-wall-base_condition--calibrated_wall")
        self.assertEqual(cd.slug("basalt's DEM against LIGGGHTS"), "basalts-dem-against-liggghts")


if __name__ == "__main__":
    unittest.main(argv=sys.argv[:1])
