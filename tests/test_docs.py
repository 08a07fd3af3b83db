"""The numbers quoted in the docs are the current code's (``experiments/check_docs.py``).

Project standard: every number in ``docs/`` that the code produces is marked and
regenerated from the code. These tests check the marked numbers against their sources
(the definition of "the document quotes the code": the rendered value equals the marked
text, character for character, so no tolerance), and that the checker reports and fixes a
wrong number.
"""

from __future__ import annotations

import importlib.util
import os
import shutil
import sys

import pytest

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))


def _load():
    spec = importlib.util.spec_from_file_location(
        "check_docs", os.path.join(ROOT, "experiments", "check_docs.py")
    )
    mod = importlib.util.module_from_spec(spec)
    sys.modules.setdefault("check_docs", mod)
    spec.loader.exec_module(mod)
    return mod


cd = _load()
TABLE3 = os.path.join(ROOT, cd.TABLE3)
KNOCK = os.path.join(ROOT, cd.KNOCK)
CHEAP = ("file", "code", "study", "knock")  # study and knock read from committed runs


def test_docs_match_committed_results_and_cheap_computations():
    """Every marked number whose source is a committed result file, a constant or a cheap
    computation of the code, and every study and knock-table number against the committed
    runs (``experiments/results/paper``, ``experiments/results/vibration``), equals the
    doc's text."""
    bad = cd.run(kinds=CHEAP, table3=TABLE3, knock=KNOCK, verbose=False)
    assert not bad, "\n".join(map(str, bad))


def test_every_owned_doc_is_marked():
    """Each document this check owns quotes at least one marked number (a doc that lost
    its markers would pass silently otherwise)."""
    ctx = cd.Context(TABLE3, KNOCK)
    for rel in cd.DOCS:
        _, n, _ = cd.process(os.path.join(ROOT, rel), ctx, kinds=CHEAP)
        assert n > 0, rel


def test_wrong_number_is_reported_and_filled(tmp_path):
    """A deliberately wrong marked number in a copy of the README is reported with its
    key, the doc's text and the source's; ``fill`` restores the committed text exactly."""
    src = os.path.join(ROOT, "README.md")
    with open(src, encoding="utf-8") as f:
        good = f.read()
    marker = "<!-- num:env.hours_per_step|.0f -->25<!-- /num -->"
    assert marker in good
    copy = tmp_path / "README.md"
    shutil.copy(src, copy)
    copy.write_text(good.replace(marker, marker.replace("-->25<", "-->26<")), encoding="utf-8")

    bad = cd.run([str(copy)], kinds=("file", "code"), verbose=False)
    assert [(b.key, b.doc, b.code) for b in bad] == [("env.hours_per_step", "26", "25")]
    assert bad[0].line == good[: good.index(marker)].count("\n") + 1

    cd.run([str(copy)], kinds=("file", "code"), fill=True, verbose=False)
    assert copy.read_text(encoding="utf-8") == good
    assert cd.run([str(copy)], kinds=("file", "code"), verbose=False) == []


def _stale(text, kinds):
    """``text`` with every marked value and table of ``kinds`` outside fenced blocks
    replaced by ``STALE`` (what a doc looks like after the results changed)."""
    parts = cd.FENCE_RE.split(text)
    for i in range(0, len(parts), 2):

        def table(m):
            if cd.kind_of(m.group("key")) not in kinds:
                return m.group(0)
            return f"<!-- table:{m.group('key')} -->\nSTALE\n<!-- /table -->"

        def num(m):
            if cd.kind_of(m.group("key")) not in kinds:
                return m.group(0)
            fmt = f"|{m.group('fmt')}" if m.group("fmt") else ""
            return f"<!-- num:{m.group('key')}{fmt} -->STALE<!-- /num -->"

        parts[i] = cd.NUM_RE.sub(num, cd.TABLE_RE.sub(table, parts[i]))
    return "".join(parts)


def test_fill_restores_every_doc_and_is_idempotent():
    """Definition of a working ``--fill``: in every checked doc with every cheap-source
    value and table made stale, one fill gives back the committed text exactly (the
    committed docs match their sources: the test above), and a second fill changes
    nothing and reports nothing. Covers every key the docs use, tables included."""
    ctx = cd.Context(TABLE3, KNOCK)
    for rel in cd.DOCS + cd.UNMARKED_DOCS:
        path = os.path.join(ROOT, rel)
        with open(path, encoding="utf-8") as f:
            good = f.read()
        stale = _stale(good, CHEAP)
        bad, n, filled = cd.process(path, ctx, kinds=CHEAP, fill=True, text=stale)
        assert n > 0 and len(bad) == stale.count("STALE"), rel
        assert filled == good, rel
        bad2, _, again = cd.process(path, ctx, kinds=CHEAP, fill=True, text=filled)
        assert bad2 == [] and again == filled, rel


def test_unknown_key_and_fenced_examples(tmp_path):
    """An unknown key is an error, not a skip; markers inside a fenced code block are
    examples and are not checked."""
    p = tmp_path / "doc.md"
    p.write_text(
        "a <!-- num:no.such.key -->1<!-- /num -->\n"
        "```markdown\n<!-- num:env.hours_per_step|.0f -->99<!-- /num -->\n```\n",
        encoding="utf-8",
    )
    bad = cd.run([str(p)], kinds=cd.KINDS, verbose=False)
    assert [b.key for b in bad] == ["no.such.key"]
    assert bad[0].code.startswith("ERROR")


def test_render_writes_the_docs_number_style():
    """Exponents the short way (the docs write 7e-5, 1.0e7), thousands separators from
    the format spec, integers as integers."""
    assert cd.render(7.0e-5, ".0e") == "7e-5"
    assert cd.render(1.0e7, ".1e") == "1.0e7"
    assert cd.render(3.84e-12, ".2e") == "3.84e-12"
    assert cd.render(9182.93, ",.0f") == "9,183"
    assert cd.render(24, None) == "24"
    with pytest.raises(ValueError, match="format"):
        cd.render("text", ".1f")


@pytest.mark.slow
def test_docs_match_a_fresh_study_and_simulator_runs():
    """The whole check: simulator runs, a fresh 27-condition study and fresh knock tables
    (a few minutes)."""
    bad = cd.run(verbose=False)
    assert not bad, "\n".join(map(str, bad))


def test_committed_retention_is_what_its_units_give():
    """The full-fidelity checks' ``retention.json`` (gains, shares kept and the shares'
    CIs, quoted in docs/evaluation.md) are what ``experiments/rl_retention.py`` computes
    now from the committed per-unit table beside them (``full/units.csv``): the same
    units, groups and seeded bootstrap draws, so equal to float rounding (rel 1e-12)."""
    import json

    import pandas as pd

    sys.path.insert(0, os.path.join(ROOT, "experiments"))
    from rl_results import retention_from_units
    from rl_retention import _same

    for name in ("rl-commit", "rl-commit-grid", "rl-commit-grid-noise", "rl-commit-grid-risk",
                 "rl-commit-binned"):  # fmt: skip
        res = os.path.join(ROOT, "experiments", "results", name)
        with open(os.path.join(res, "protocol.json")) as f:
            proto = json.load(f)
        with open(os.path.join(res, "full", "retention.json")) as f:
            old = json.load(f)
        new = retention_from_units(
            pd.read_csv(os.path.join(res, "full", "units.csv")), old["policy"],
            proto["env_id"], proto["env_kwargs"], int(old["n_units"]), int(proto["n_boot"]),
            rule="ae_binned" in old,
        )  # fmt: skip
        assert _same(new, old), name


def test_committed_fidelity_loss_is_what_its_units_give():
    """Each grid folder's ``fidelity_loss.json`` (quoted in docs/evaluation.md) is what
    ``experiments/rl_fidelity_loss.py`` computes now from the committed ``full/units.csv``
    and ``commit_map.json`` (the same sums: equal to float rounding, rel 1e-12), and its
    split is a partition: moved and same unit-runs add up to all of them and to the whole
    energy difference, and every fail-only-at-full unit-run is in one of the two counts
    (the folder's ``retention`` flips)."""
    import json

    sys.path.insert(0, os.path.join(ROOT, "experiments"))
    from rl_fidelity_loss import fidelity_loss, unit_runs

    for name, policy in (("rl-commit-grid", "ppo_commit_grid"),
                         ("rl-commit-grid-noise", "ppo_commit_grid_noise"),
                         ("rl-commit-grid-risk", "ppo_commit_grid_risk"),
                         ("rl-commit-binned", "ppo_commit_binned")):  # fmt: skip
        res = os.path.join(ROOT, "experiments", "results", name)
        with open(os.path.join(res, "fidelity_loss.json")) as f:
            old = json.load(f)
        new = fidelity_loss(res, policy)
        for k, v in new.items():
            assert old[k] == pytest.approx(v, rel=1e-12) if isinstance(v, float) else old[k] == v
        a, _ = unit_runs(res, policy)
        d = a["energy_full"] - a["energy_surrogate"]
        same = d[~a["moved"]]
        assert new["moved_runs"] + len(same) == new["unit_runs"] == len(a)
        moved_sum = new["moved_share_pct"] / 100 * new["energy_difference_kwh"]
        total = moved_sum + same.sum()
        assert total == pytest.approx(new["energy_difference_kwh"], rel=1e-12)
        flips = int((a["failed_full"] & ~a["failed_surrogate"]).sum())
        assert new["same_fail_flips"] + new["moved_fail_flips"] == flips


def test_fidelity_loss_refuses_what_it_cannot_split(tmp_path):
    """A clear error: a folder without the full-fidelity check or its commit map, and a
    policy that the check did not run."""
    sys.path.insert(0, os.path.join(ROOT, "experiments"))
    from rl_fidelity_loss import fidelity_loss

    with pytest.raises(FileNotFoundError, match="commit map"):
        fidelity_loss(tmp_path, "ppo_commit_grid")
    res = os.path.join(ROOT, "experiments", "results", "rl-commit-grid")
    with pytest.raises(ValueError, match="policy='ppo'"):
        fidelity_loss(res, "ppo")
