"""report.html pages of hand-made run, suite and detection-area folders: what they show,
escaping, no network reference, the same bytes each time."""

from __future__ import annotations

import base64
import re
import shutil

import cv2
import numpy as np
import pytest
from report_folders import make_benchmark, make_detection_area, make_run, make_suite

from paddysim.cli import main as paddysim_main
from paddysim.report import render, write_report
from paddysim.report.html import Page, esc, relative_href
from paddysim.report.images import video_frames
from perception.annotate import VideoWriter

_REFS = re.compile(r"""\b(?:src|href)="([^"]*)\"""")


def _refs(page: str) -> list[str]:
    return _REFS.findall(page)


def test_a_run_page_shows_scores_hazards_moments_plots_and_files(tmp_path):
    page = render(make_run(tmp_path / "run"))
    assert "<h1>Run: crossing_farmer</h1>" in page
    for text in ("<th>MOTA</th>", "<th>IDF1</th>", "<th>HOTA</th>", "<th>IDSW</th>",
                 "<th>mIoU</th>", "e2e_fps", "main_ms.source", "Critical moments"):
        assert text in page, text
    # hazard row: actor 1, first visible 1, first detected 2 at 8 m, tracked from 1,
    # closest at frame 3 (6 m), one ID switch, tracks 5 and 9
    assert ("<tr><td>1</td><td>person</td><td>1</td><td>2</td><td>8</td><td>1</td>"
            "<td>3</td><td>6</td><td>1</td><td>5, 9</td></tr>") in page
    captions = re.findall(r"<figcaption>(.*?)</figcaption>", page)
    assert captions == ["frame 2: actor 1 first detected at 8.0 m",
                        "frame 3: actor 1 track 5 -&gt; 9",
                        "frame 3: actor 1 closest, 6.0 m", "iou_per_frame.png"]
    assert "no video in this folder" in page
    srcs = [r for r in _refs(page) if r.startswith("data:")]
    assert [s[:22] for s in srcs] == ["data:image/jpeg;base64"] * 3 + ["data:image/png;base64,"]
    links = [r for r in _refs(page) if not r.startswith("data:")]
    assert links == ["det.txt", "gt.jsonl", "iou_per_frame.png", "report.json",
                     "scenario.yaml", "tracks.txt"]


def test_a_hostile_scenario_name_is_escaped(tmp_path):
    page = render(make_run(tmp_path / "run", "<script>alert('x')</script>"))
    assert "<script" not in page.lower()
    assert "&lt;script&gt;alert(&#x27;x&#x27;)&lt;/script&gt;" in page


def test_pages_reference_nothing_on_a_network(tmp_path):
    pages = [render(make_run(tmp_path / "run")), render(make_suite(tmp_path / "suite")),
             render(make_detection_area(tmp_path / "area")),
             render(make_benchmark(tmp_path / "bench"))]
    for page in pages:
        assert "http://" not in page and "https://" not in page
        for ref in _refs(page):
            assert ref.startswith("data:image/") or re.fullmatch(r"[\w./-]+", ref), ref
        assert "<script" not in page and "<link" not in page and "@import" not in page


def test_the_same_folder_gives_the_same_bytes_wherever_it_lies(tmp_path):
    first = write_report(make_suite(tmp_path / "a" / "suite")).read_bytes()
    again = write_report(tmp_path / "a" / "suite").read_bytes()  # report.html now there too
    shutil.copytree(tmp_path / "a" / "suite", tmp_path / "b" / "suite")
    moved = write_report(tmp_path / "b" / "suite").read_bytes()
    assert first == again == moved
    run_page = (tmp_path / "a" / "suite" / "crossing_farmer" / "report.html").read_bytes()
    assert run_page == (tmp_path / "b" / "suite" / "crossing_farmer" / "report.html").read_bytes()


def test_a_suite_page_has_the_scenario_by_expectation_table_and_links(tmp_path):
    folder = make_suite(tmp_path / "suite")
    page = write_report(folder, "nightly").read_text()
    assert "<h1>Suite: nightly</h1>" in page
    assert ('<tr class="pass"><td>crossing_farmer</td><td></td>'
            "<td>1 ✓ (&lt;= 1)</td><td>pass</td></tr>") in page
    assert ('<tr class="fail"><td>buffalo_herd</td><td>0.75 ✗ (&gt;= 0.8)</td>'
            "<td></td><td>FAIL</td></tr>") in page
    assert "<th>detection.mIoU</th><th>tracking.IDSW</th>" in page
    assert "<tr><td>combined</td><td>-</td><td>2</td><td>-</td><td>-</td></tr>" in page
    assert _refs(page)[:2] == ["buffalo_herd/report.html", "crossing_farmer/report.html"] or \
        _refs(page)[:2] == ["crossing_farmer/report.html", "buffalo_herd/report.html"]
    assert (folder / "buffalo_herd" / "report.html").is_file()


def test_a_detection_area_page_has_zone_scores_heat_maps_and_cells(tmp_path):
    page = render(make_detection_area(tmp_path / "area"))
    assert "<th>stop_zone_coverage</th>" in page and "<td>0.5</td>" in page
    assert "<figcaption>heatmap_farmer_standing.png</figcaption>" in page
    assert "<details><summary>every cell (2 records)</summary>" in page


def test_a_benchmark_page_has_the_overall_score_and_a_row_a_case(tmp_path):
    page = render(make_benchmark(tmp_path / "bench"))
    assert "<h1>Benchmark: bench</h1>" in page
    assert "<tr><td>score</td><td>0.875</td></tr>" in page
    assert ("<tr><th>case</th><th>kind</th><th>episodes</th><th>collision_rate</th>"
            "<th>needless_stop_rate</th></tr>") in page
    assert ("<tr><td>crossing_near_mid</td><td>hazard</td><td>2</td><td>0</td><td>-</td>"
            "</tr>") in page
    assert "<details><summary>crossing_near_mid: 2 episodes</summary>" in page
    assert '<a href="summary.md">' in page
    assert "<h2>By scene condition</h2>" in page
    assert "<tr><td>noon</td><td>1</td><td>2</td><td>0.75</td><td>11.5</td><td>0</td></tr>" \
        in page
    # the critical moment: the thumbnail of the worst episode (seed 1 touched the machine)
    assert "<h2>Critical moments</h2>" in page
    assert "crossing_near_mid seed 1: contact with the stopped machine, least gap 0.00 m" in page
    assert page.count('src="data:image/jpeg;base64,') == 1


def test_the_worst_episode_is_a_collision_then_a_contact_then_the_least_gap():
    from paddysim.report.benchmark import worst_episode

    def ep(seed, **kw):
        return {"status": "ok", "seed": seed, "collision": False, "contact": False,
                "min_distance_m": 1.0, **kw}

    assert worst_episode([ep(0, min_distance_m=0.5), ep(1, contact=True, min_distance_m=0.9),
                          ep(2, collision=True)])["seed"] == 2
    assert worst_episode([ep(0, min_distance_m=0.5), ep(1, contact=True)])["seed"] == 1
    assert worst_episode([ep(0), ep(1, min_distance_m=0.4), ep(2, min_distance_m=0.4)]
                         )["seed"] == 1
    assert worst_episode([{"status": "failed", "seed": 0}]) is None and worst_episode(None) is None


def test_any_other_json_shows_as_tables(tmp_path):
    folder = tmp_path / "cmp"
    folder.mkdir()
    (folder / "compare.json").write_text(
        '{"key": "tracker.max_age", "values": [15, 30], '
        '"totals": [{"value": 15, "errors": 0}, {"value": 30, "errors": 1}]}')
    page = render(folder)
    assert "<h1>Suite comparison: cmp</h1>" in page
    assert "<tr><td>values</td><td>15, 30</td></tr>" in page
    assert "<tr><th>value</th><th>errors</th></tr><tr><td>15</td><td>0</td></tr>" in page


def test_links_must_be_relative_and_text_is_escaped():
    for bad in ("http://example.org/x.png", "https://cdn/x.js", "javascript:alert(1)",
                "/etc/passwd", "file:///etc/passwd"):
        with pytest.raises(ValueError):
            relative_href(bad)
    assert relative_href("sub/video.mp4") == "sub/video.mp4"
    assert esc('<a href="x">&') == "&lt;a href=&quot;x&quot;&gt;&amp;"
    with pytest.raises(ValueError):
        Page("t").image("http://example.org/a.png", "remote")


def test_the_report_command_writes_the_page_and_refuses_other_folders(tmp_path, capsys):
    folder = make_detection_area(tmp_path / "area")
    assert paddysim_main(["report", str(folder)]) == 0
    assert capsys.readouterr().out.strip() == str(folder / "report.html")
    (tmp_path / "plain").mkdir()
    assert paddysim_main(["report", str(tmp_path / "plain")]) == 2
    err = capsys.readouterr().err
    assert "not a report folder" in err and "Traceback" not in err
    (folder / "detection_area.json").write_text("{broken")
    assert paddysim_main(["report", str(folder)]) == 2
    err = capsys.readouterr().err
    assert "detection_area.json: not valid JSON" in err and "Traceback" not in err


def test_thumbnails_are_the_video_frames_of_the_moments(tmp_path):
    folder = make_run(tmp_path / "run")
    writer = VideoWriter(folder / "video.mp4", 10.0)
    for k in range(4):  # frame k all one grey level, 40 + 50 k
        writer.write(np.full((48, 64, 3), 40 + 50 * k, np.uint8))
    writer.close()
    frames = video_frames(folder / "video.mp4", {1, 2})
    assert sorted(frames) == [1, 2]
    assert [round(float(frames[k].mean()) / 10) for k in (1, 2)] == [9, 14]
    page = render(folder)
    assert "no video in this folder" not in page and 'src="video.mp4"' in page
    first = re.search(r'src="data:image/jpeg;base64,([^"]+)"', page)[1]
    thumb = cv2.imdecode(np.frombuffer(base64.b64decode(first), np.uint8), cv2.IMREAD_COLOR)
    assert thumb.shape == (270, 360, 3)  # scaled to 360 px wide
    assert abs(float(np.median(thumb)) - 90) < 8  # frame 2 (index 1) under its boxes


def test_hostile_file_names_are_links_to_those_files(tmp_path):
    folder = make_run(tmp_path / "run")
    for name in ("javascript:alert(1)", "<img src=x onerror=alert(1)>", "a#b?c"):
        (folder / name).write_text("x")
    page = render(folder)
    links = [r for r in _refs(page) if not r.startswith("data:")]
    assert "a%23b%3Fc" in links and "javascript%3Aalert%281%29" in links
    assert "%3Cimg%20src%3Dx%20onerror%3Dalert%281%29%3E" in links
    assert "<img src=x" not in page and "&lt;img src=x onerror=alert(1)&gt;" in page
