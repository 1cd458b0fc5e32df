"""`hapticloc report --quick`: every figure is a valid, non-blank PNG of its documented size, the HTML references
only files that exist (and nothing on the network), and headless Chromium renders it to a non-blank page."""
import html.parser
import json
import os
import shutil
import struct
import subprocess
import zlib

import numpy as np
import pytest

from conftest import cli

FEATURES = ("bump", "snap", "grommet")
PER_FEATURE = ("fig5b", "fig5c", "fig5d", "fig6abc", "fig6d", "fig8", "fig9", "fig10", "fig11a", "fig12", "curves",
               "particles", "loglik")


@pytest.fixture(scope="module")
def report(tmp_path_factory):
    out = tmp_path_factory.mktemp("report")
    r = subprocess.run([cli(), "report", "--out", str(out), "--quick"], capture_output=True, text=True,
                       env={**os.environ, "HAPTICLOC_PROGRESS": "never"})
    assert r.returncode == 0, r.stderr
    assert r.stdout.strip() == f"hapticloc report: {out / 'index.html'}"
    return out


def gif_info(path):
    """(width, height, frames) of a GIF: its logical screen, and the frames Pillow counts."""
    with open(path, "rb") as f:
        head = f.read(10)
    assert head[:6] in (b"GIF87a", b"GIF89a"), f"{path} is not a GIF"
    w, h = struct.unpack("<HH", head[6:10])
    from PIL import Image
    with Image.open(path) as im:
        return w, h, im.n_frames


def png_size(path):
    with open(path, "rb") as f:
        head = f.read(33)
    assert head[:8] == b"\x89PNG\r\n\x1a\n", f"{path} is not a PNG"
    assert head[12:16] == b"IHDR"
    (length,) = struct.unpack(">I", head[8:12])
    w, h = struct.unpack(">II", head[16:24])
    assert zlib.crc32(head[12:16 + length]) == struct.unpack(">I", head[16 + length:20 + length])[0], "bad IHDR CRC"
    return w, h


def not_blank(path):
    import matplotlib.image
    img = matplotlib.image.imread(str(path))[..., :3]
    # Not one colour, and a real share of the pixels is not the background.
    background = np.median(img.reshape(-1, 3), axis=0)
    drawn = (np.abs(img - background).sum(axis=2) > 0.1).mean()
    return img.std() > 0.02 and drawn > 0.01


def test_every_figure_exists_is_a_png_of_its_size_and_not_blank(report):
    manifest = json.loads((report / "figures.json").read_text())
    names = {f["file"] for f in manifest["figures"]}
    expected = ({f"{n}_{feat}.png" for n in PER_FEATURE for feat in FEATURES} | {"fig7.png", "fig11b.png"}
                | {f"particles_{feat}.gif" for feat in FEATURES})
    assert expected <= names, sorted(expected - names)
    for f in manifest["figures"]:
        p = report / f["file"]
        assert p.is_file(), f["file"]
        if f["file"].endswith(".gif"):
            w, h, frames = gif_info(p)
            assert (w, h) == (f["width"], f["height"]) and frames > 10, f["file"]
            from PIL import Image
            with Image.open(p) as im:
                im.seek(frames - 1)
                last = report / (f["file"] + ".last.png")
                im.convert("RGB").save(last)
            assert not_blank(last), f"{f['file']} is blank"
            last.unlink()
            continue
        assert png_size(p) == (f["width"], f["height"]), f["file"]
        assert not_blank(p), f"{f['file']} is blank"


class Refs(html.parser.HTMLParser):
    def __init__(self):
        super().__init__()
        self.refs, self.figures, self.captions, self.headings = [], 0, 0, []
        self._h2 = False

    def handle_starttag(self, tag, attrs):
        a = dict(attrs)
        for key in ("src", "href"):
            if key in a:
                self.refs.append(a[key])
        self.figures += tag == "img"
        self.captions += tag == "figcaption"
        self._h2 = tag == "h2"

    def handle_data(self, data):
        if self._h2:
            self.headings.append(data)
            self._h2 = False


def test_the_html_references_only_files_that_exist_in_the_paper_order(report):
    p = Refs()
    p.feed((report / "index.html").read_text(encoding="utf-8"))
    assert p.refs, "no images referenced"
    for ref in p.refs:
        assert "://" not in ref and not ref.startswith("/"), f"not self-contained: {ref}"
        assert (report / ref).is_file(), ref
    manifest = json.loads((report / "figures.json").read_text())
    assert p.figures == len(manifest["figures"]) == p.captions  # every figure has a caption
    order = [h.split("—")[0].strip() for h in p.headings if h.startswith("Fig.")]
    assert order == ["Fig. 5", "Fig. 6 (a)–(c)", "Fig. 6 (d) and Fig. 7", "Fig. 8", "Fig. 9", "Fig. 10", "Fig. 11",
                     "Fig. 12"]
    text = (report / "index.html").read_text(encoding="utf-8")
    assert "seeds" in text and "1, 2" in text and "proprio+tactile-gmm-onoff" in text


def test_headless_chromium_renders_the_report(report, tmp_path):
    chromium = shutil.which("chromium")
    assert chromium, "chromium is not installed (bash scripts/setup.sh installs it)"
    shot = tmp_path / "shot.png"
    r = subprocess.run([chromium, "--headless", "--no-sandbox", "--disable-gpu", "--hide-scrollbars",
                        "--window-size=1280,2400", f"--screenshot={shot}", (report / "index.html").as_uri()],
                       capture_output=True, text=True, timeout=180)
    assert shot.is_file(), r.stderr[-2000:]
    assert png_size(shot) == (1280, 2400)
    assert not_blank(shot)


def test_bad_report_options_are_usage_errors(tmp_path):
    r = subprocess.run([cli(), "report", "--out", str(tmp_path / "r"), "--models", "no-such-model", "--quick"],
                       capture_output=True, text=True)
    assert r.returncode == 2
    assert "unknown model 'no-such-model'" in r.stderr
    assert not (tmp_path / "r" / "index.html").exists()
    r = subprocess.run([cli(), "report", "--out", str(tmp_path / "r"), "--seeds", "1,x"], capture_output=True, text=True)
    assert r.returncode == 2 and "--seeds" in r.stderr
