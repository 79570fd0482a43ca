"""compare(): the contact sheet, the metrics and their JSON file."""

from __future__ import annotations

import json

import numpy as np
import pytest
from PIL import Image

from specshade.render import compare, image_metrics

SIZE = (64, 48)


def test_compare_writes_sheet_and_metrics(tmp_path):
    report = compare(
        "sphere", ["Pow2_Schlick", "schlick", "exact"], 64, tmp_path / "out", size=SIZE
    )
    sheet = tmp_path / "out" / "contact_sheet.png"
    metrics_file = tmp_path / "out" / "metrics.json"
    assert sheet.exists() and metrics_file.exists()
    assert sorted(p.name for p in (tmp_path / "out").iterdir()) == [
        "contact_sheet.png",
        "metrics.json",
    ]
    with Image.open(sheet) as image:
        assert image.size[0] > 300 and image.size[1] > 300
    assert json.loads(metrics_file.read_text()) == json.loads(json.dumps(report))
    methods = report["methods"]
    assert list(methods) == ["pow2-schlick", "schlick", "exact"]
    exact = methods["exact"]
    assert exact["max_abs_error"] == 0.0 and exact["psnr"] is None and exact["ssim"] == 1.0
    assert exact["share_off_by_more_than_1_255"] == 0.0
    # Schlick's lobe is much wider than t**64; the fitted power-of-two form is close.
    assert methods["schlick"]["max_abs_error"] > methods["pow2-schlick"]["max_abs_error"] > 0.0
    assert methods["pow2-schlick"]["psnr"] > methods["schlick"]["psnr"]
    for values in methods.values():
        assert set(values) == {
            "max_abs_error",
            "mean_abs_error",
            "psnr",
            "ssim",
            "share_off_by_more_than_1_255",
        }
        assert 0.0 <= values["share_off_by_more_than_1_255"] <= 1.0


def test_compare_takes_options_per_method_and_saves_images(tmp_path):
    report = compare(
        "sphere",
        {"pow2-schlick": {"squarings": 2}, "lut": {"interpolation": "nearest", "samples": 64}},
        32,
        tmp_path,
        size=SIZE,
        save_images=True,
    )
    assert list(report["methods"]) == [
        "pow2-schlick(squarings=2)",
        "lut(interpolation=nearest, samples=64)",
    ]
    assert (tmp_path / "pow2-schlick_squarings=2_.png").exists()


def test_image_metrics_on_known_images():
    reference = np.zeros((16, 16, 3))
    image = reference.copy()
    image[0, 0, 0] = 0.5
    image[1, 1, 1] = 0.003  # below one 8-bit step
    values = image_metrics(reference, image)
    assert values["max_abs_error"] == 0.5
    assert values["mean_abs_error"] == pytest.approx(0.503 / (16 * 16 * 3))
    assert values["share_off_by_more_than_1_255"] == pytest.approx(1 / 256)
    assert values["psnr"] == pytest.approx(10 * np.log10(1 / ((0.25 + 0.003**2) / (16 * 16 * 3))))
    assert values["ssim"] < 1.0


@pytest.mark.parametrize(
    "methods, size, message",
    [
        ([], SIZE, "at least one method"),
        (["no-such-method"], SIZE, "unknown method"),
        ({"exact": 3}, SIZE, "must be a dict"),
        (["exact"], (6, 48), "outside"),
        (["exact"], (0, 0), "outside"),
    ],
)
def test_compare_rejects_bad_arguments(tmp_path, methods, size, message):
    with pytest.raises(ValueError, match=message):
        compare("sphere", methods, 32, tmp_path, size=size)


def test_compare_refuses_a_file_as_folder(tmp_path):
    target = tmp_path / "file"
    target.write_text("")
    with pytest.raises(ValueError, match="not a folder"):
        compare("sphere", ["exact"], 32, target, size=SIZE)


def test_one_8_bit_step_is_not_more_than_one_step():
    reference = np.arange(256, dtype=np.float64)[:255].reshape(15, 17, 1).repeat(3, axis=2)
    image = reference + 1.0
    values = image_metrics(reference / 255.0, image / 255.0)
    assert values["share_off_by_more_than_1_255"] == 0.0
    image[0, 0, 1] += 1.0
    values = image_metrics(reference / 255.0, image / 255.0)
    assert values["share_off_by_more_than_1_255"] == pytest.approx(1 / 255)
