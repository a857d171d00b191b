"""Curves: the paper's per-episode statistics and segment averages, bootstrap intervals, figures."""
import numpy as np
import pandas as pd
import pytest

from analysis.curves import episode_stats, final_performance, load_episodes, log_segment_stats, segment_stats
from analysis.runner import run_tasks
from analysis.reproduce import reproduce_tabular
from analysis.tabular import PROTOCOLS, Protocol, tabular_tasks
from hsa_theory.learners import TabularConfig


def test_segment_stats_average_the_per_episode_mean_and_std():
    rng = np.random.default_rng(0)
    x = rng.integers(0, 4, size=(5000, 7)).astype(float)
    seg = segment_stats(episode_stats(pd.DataFrame(x)), 1000)
    mean = x.mean(axis=1).reshape(5, 1000).mean(axis=1)
    std = x.std(axis=1, ddof=1).reshape(5, 1000).mean(axis=1)
    assert np.allclose(seg["mean"], mean) and np.allclose(seg["std"], std)
    assert seg["episode"].tolist() == [0, 1000, 2000, 3000, 4000]
    assert len(segment_stats(episode_stats(pd.DataFrame(x[:4500])), 1000)) == 4   # partial block dropped
    with pytest.raises(ValueError, match="shorter than one segment"):
        segment_stats(episode_stats(pd.DataFrame(x[:10])), 1000)


def test_log_segments_cover_every_episode_once():
    st = episode_stats(pd.DataFrame(np.arange(12345.0)[:, None].repeat(2, axis=1)))
    seg = log_segment_stats(st, 20)
    assert seg["episodes"].sum() == 12345 and seg["episode"].iloc[0] == 1 and (np.diff(seg["episode"]) > 0).all()
    assert (seg["episodes"].iloc[:5] == 1).all()
    start = seg["episode"].to_numpy(int) - 1
    assert np.allclose(seg["mean"], [np.arange(a, a + k).mean() for a, k in zip(start, seg["episodes"])])


def test_final_performance_bootstrap_interval():
    rng = np.random.default_rng(1)
    wide = pd.DataFrame(rng.normal(2.0, 0.5, size=(3000, 30)))
    f = final_performance(wide, last=1000, seed=3)
    per = wide.iloc[-1000:].mean(axis=0)
    assert f["mean"] == pytest.approx(per.mean()) and f["std"] == pytest.approx(per.std(ddof=1))
    assert f["ci"][0] < f["mean"] < f["ci"][1] and f["ci"][1] - f["ci"][0] < 0.05
    assert final_performance(wide, last=1000, seed=3) == f
    assert final_performance(pd.DataFrame(np.ones((10, 3))))["ci"] == [1.0, 1.0]


@pytest.fixture(scope="module")
def tiny_protocol():
    """Both figures' variants at m = 4, n = 1, short enough for the test suite."""
    return Protocol((TabularConfig(m=4, n=1, episodes=20_000), TabularConfig(m=4, n=1, sensor="faulty", episodes=20_000),
                     TabularConfig(variant="lookahead", m=4, n=1, episodes=1000),
                     TabularConfig(variant="deictic", m=4, n=1, episodes=1000)), realizations=3, seed=5)


def test_reproduce_tabular_draws_both_figures_and_resumes(tmp_path, monkeypatch, capsys, tiny_protocol):
    monkeypatch.setitem(PROTOCOLS, "quick", tiny_protocol)
    r = reproduce_tabular(tmp_path, "quick", jobs=1)
    printed = capsys.readouterr().out
    for name in ("tabular_faulty", "tabular_variants"):
        assert (tmp_path / f"{name}.png").stat().st_size > 10_000 and (tmp_path / f"{name}.pdf").exists()
        assert name in printed
    assert r["runs"]["ran"] == 12 and r["figures"]["faulty"]["optimum"] == 1
    assert sorted(r["files"]) == ["tabular/", "tabular_faulty.pdf", "tabular_faulty.png", "tabular_variants.pdf",
                                  "tabular_variants.png"]
    std = r["figures"]["faulty"]["curves"][0]
    wide = load_episodes(tmp_path / "tabular", "standard-reduced-sarsa")
    assert std["variant"] == "standard-reduced-sarsa" and f"{std['final']['mean']:.3f}" in printed
    assert std["final"]["mean"] == pytest.approx(wide.iloc[-1000:].to_numpy().mean())
    assert std["last_point_mean"] == pytest.approx(wide.iloc[19_000:].to_numpy().mean())
    assert reproduce_tabular(tmp_path, "quick", jobs=1)["runs"]["skipped"] == 12
    with pytest.raises(ValueError, match="unknown preset"):
        reproduce_tabular(tmp_path, "full", jobs=1)


def test_figure_scripts_command_line(tmp_path, capsys, tiny_protocol):
    from paper_figs import tabular_faulty, tabular_variants
    run_tasks(tabular_tasks(list(tiny_protocol.configs[:1]), range(2)), tmp_path, progress=False)
    assert tabular_faulty.main([str(tmp_path)]) == 2              # no faulty-sensor runs there
    assert "no realizations of standard-faulty-sarsa" in capsys.readouterr().err
    run_tasks(tabular_tasks(list(tiny_protocol.configs), range(2)), tmp_path, resume=True, progress=False)
    assert tabular_variants.main([str(tmp_path), "--out", str(tmp_path / "figs")]) == 0
    assert (tmp_path / "figs" / "tabular_variants.pdf").exists()
