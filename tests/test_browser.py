"""The lobe in a real browser: the report's explorer and the three.js patch, each drawn by
headless Chromium (WebGL 2 on SwiftShader) and held to the software renderer.

The software renderer (:func:`specshade.render.render`) is the independent reference for
every frame: the browser's pixels come from the exported GLSL on the GPU, the reference's
from the numpy formula in a numba loop, through two different rasterizers. They differ only
on silhouette pixels (whose centres the two rasterizers round differently) and by float32
rounding elsewhere, so each frame must agree within 2/255 on at least 99 % of its pixels.
"""

from __future__ import annotations

import base64
import math
import shutil
import subprocess
from pathlib import Path

import numpy as np
import pytest

from chromium import (
    REPOSITORY,
    Page,
    explorer_frame,
    frame_pixels,
    launch,
    missing,
    open_explorer,
    share_within,
)
from specshade.analysis.explorer import EXPLORER_N, write_explorer
from specshade.analysis.metrics import measure
from specshade.render import render
from specshade.render.scene import Material, load_scene

pytestmark = pytest.mark.slow  # headless Chromium

TEAPOT_SIZE = (480, 360)  # the explorer's teapot frame: the report's comparison size
AGREEMENT_STEPS = 2
AGREEMENT_SHARE = 0.99


@pytest.fixture(scope="module")
def browser():
    try:
        from playwright.sync_api import sync_playwright
    except ImportError:
        missing("Playwright is not installed (pip install playwright)")
    try:
        manager = sync_playwright().start()
    except Exception as error:  # the driver could not start
        missing(f"Playwright cannot start: {error}")
    try:
        chromium = launch(manager)
    except Exception as error:
        manager.stop()
        missing(f"Chromium cannot start: {error}")
    yield chromium
    chromium.close()
    manager.stop()


@pytest.fixture(scope="module")
def explorer(tmp_path_factory) -> Path:
    """The report's explorer page, written once for the module."""
    return write_explorer(tmp_path_factory.mktemp("explorer"))


@pytest.fixture
def page(browser):
    opened = Page(browser)
    yield opened
    opened.close()


def software_teapot(method: str, n: float, **options) -> np.ndarray:
    return render("teapot", method, n, size=TEAPOT_SIZE, **options).srgb8


def highlight_difference(a: np.ndarray, b: np.ndarray) -> float:
    """Mean absolute difference, in 8-bit steps, over the pixels where they differ at all."""
    difference = np.abs(a.astype(np.int16) - b.astype(np.int16)).max(axis=2)
    return float(difference.mean())


# --------------------------------------------------------------------------- the explorer


@pytest.mark.parametrize(
    "method, n, scene, extra",
    [
        ("pow2-schlick", 64, "teapot", ""),
        ("schlick", 8, "spheres", ""),
        ("lut", 100, "teapot", ""),
        ("chebyshev", 300, "plot", "&degree=8"),
        ("kuijk-blake", 1024, "teapot", "&view=error&scale=16"),
        ("pow2-linear", 2, "spheres", "&squarings=1"),
        ("taylor", 32, "plot", "&terms=4"),
        ("pow2-poly", 37.5, "teapot", "&degree=3"),
        ("spherical-gaussian", 16, "spheres", ""),
        ("pow2-rational", 5.5, "teapot", ""),
        ("pow2-rational", 300, "plot", ""),
    ],
)
def test_the_explorer_loads_from_disk_and_draws_without_errors(
    page, explorer, method, n, scene, extra, tmp_path
):
    query = f"?method={method}&n={n}&scene={scene}{extra}"
    state = open_explorer(page, explorer, query)
    assert page.errors == [], page.errors
    assert page.warnings == [], page.warnings
    assert (state["method"], state["n"], state["scene"]) == (method, n, scene)
    if "=" in extra:
        option, value = extra.lstrip("&").split("&")[0].split("=")
        if option not in ("view",):
            assert state["option"] == int(value)
    shot = tmp_path / "shot.png"
    page.page.screenshot(path=str(shot))
    assert shot.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
    if scene == "plot":
        assert page.page.locator("#plot").is_visible()
        assert not page.page.locator("#frame").is_visible()
    elif "view=error" not in extra:  # a heat map is black where the lobes agree
        frame = explorer_frame(page)
        assert np.count_nonzero(frame.max(axis=2)) > 0.05 * frame.shape[0] * frame.shape[1]
    # The page shows the shader it draws with: the library's export, not its own.
    shown = page.page.locator("#shader-code").text_content()
    assert shown.startswith(f"// specshade {method}")
    assert "float spec_lobe(float t, float n)" in shown


def test_the_exact_teapot_matches_the_software_renderer(page, explorer):
    open_explorer(page, explorer, "?method=exact&n=64&scene=teapot")
    browser_frame = explorer_frame(page)
    reference = software_teapot("exact", 64)
    assert browser_frame.shape == reference.shape
    assert share_within(browser_frame, reference, AGREEMENT_STEPS) >= AGREEMENT_SHARE
    assert page.errors == []


@pytest.mark.parametrize("method, n", [("pow2-schlick", 64), ("lut", 64), ("schlick", 16)])
def test_a_method_teapot_matches_the_software_renderer_with_that_method(page, explorer, method, n):
    open_explorer(page, explorer, f"?method={method}&n={n}&scene=teapot")
    options = {"squarings": 3} if method == "pow2-schlick" else {}
    reference = software_teapot(method, n, **options)
    assert share_within(explorer_frame(page), reference, AGREEMENT_STEPS) >= AGREEMENT_SHARE


def test_methods_with_different_errors_show_measurably_different_highlights(page, explorer):
    frames = {}
    for method in ("exact", "schlick", "pow2-schlick"):
        open_explorer(page, explorer, f"?method={method}&n=64&scene=teapot")
        frames[method] = explorer_frame(page)
    schlick = highlight_difference(frames["schlick"], frames["exact"])
    pow2 = highlight_difference(frames["pow2-schlick"], frames["exact"])
    # The library's errors at n = 64 order them the same way.
    assert (
        measure("schlick", 64)["max_rel_error"]
        > 10 * measure("pow2-schlick", 64, squarings=3)["max_rel_error"]
    )
    assert schlick > 4 * pow2
    changed = np.abs(frames["schlick"].astype(int) - frames["exact"].astype(int)).max(axis=2)
    assert np.count_nonzero(changed > 8) > 500  # a visibly different highlight
    # ... and the software renderer sees the same difference.
    software = highlight_difference(software_teapot("schlick", 64), software_teapot("exact", 64))
    assert schlick == pytest.approx(software, rel=0.05)


def test_the_error_heat_map_is_black_for_exact_and_lit_where_schlick_errs(page, explorer):
    open_explorer(page, explorer, "?method=exact&n=64&scene=teapot&view=error&scale=1")
    assert explorer_frame(page).max() == 0
    open_explorer(page, explorer, "?method=schlick&n=64&scene=teapot&view=error&scale=16")
    heat = explorer_frame(page)
    approximation = software_teapot("schlick", 64)
    exact = software_teapot("exact", 64)
    difference = np.abs(approximation.astype(int) - exact.astype(int)).max(axis=2)
    # Where the software renderer's two images differ by a full scale or more, the heat
    # map is white-hot (red and green at their top); where they agree it is black.
    hot = difference >= 20
    assert hot.sum() > 100
    assert np.mean(heat[hot][:, 0] >= 250) > 0.95
    cold = difference == 0
    assert np.mean(heat[cold].max(axis=1) <= 16) > 0.99
    assert "16/255" in page.page.locator("#legend").text_content()


@pytest.mark.parametrize(
    "method, n",
    [
        ("schlick", 16),
        ("exact", 200),
        ("lyon", 64),
        ("pow2-schlick", 64),
        ("lut", 64),
        ("pow2-poly", 64),
        ("spherical-gaussian", 200),
        ("pow2-rational", 64),
    ],
)
def test_the_shader_error_measured_in_the_browser_agrees_with_the_library(
    page, explorer, method, n
):
    """The page evaluates the exported shader on the GPU; the library measures its formula
    in float64 on a finer grid. Where the shader's constants are the library's (closed
    forms; the pow2 fits of the run-time n, within their stated fit error), they agree."""
    state = open_explorer(page, explorer, f"?method={method}&n={n}&scene=plot")
    measured = page.page.evaluate("specshadeExplorer.measured")
    options = {"squarings": state["option"]} if method == "pow2-schlick" else {}
    library = measure(method, n, **options)["max_rel_error"]
    # float32 rounding, plus for pow (exact) what GLSL ES 3.00 allows it: pow is
    # exp2(n log2 t), with log2 within 2^-21 absolute near 1, which n multiplies.
    allowed = 2e-6 + (math.log(2.0) * n * 2.0**-21 if method == "exact" else 0.0)
    if method in ("pow2-poly", "pow2-rational"):
        # Their errors (3e-6 and 1.6e-6 at n = 64) are as small as the effect of the GPU's t,
        # computed with a division that may be an ulp off the page's: t^n then moves by n
        # ulps of t (and pow2-rational's own division, raised to 2^4, by 16 of its ulps).
        allowed += n * 2.0**-24
    assert measured["max_rel_error"] == pytest.approx(library, rel=0.1, abs=allowed)


def test_every_method_and_option_value_compiles_and_measures_as_the_library(page, explorer):
    """Every method the page offers (each with a run-time n) with every option value, each at one of
    n = 3, 64, 200 in turn: the shader compiles, and its error measured on the GPU is the
    library's (float32 rounding aside). power-angle evaluates cos on the GPU, to which GLSL
    ES 3.00 gives no precision requirement: SwiftShader's moves its error at n = 200 from
    0.51 % to 0.78 %, so it is held to 0.5 % absolute instead."""
    from specshade.analysis.explorer import VARIANT_OPTIONS, runtime_method_names

    open_explorer(page, explorer, "?scene=plot")
    checked = 0
    for name in runtime_method_names():
        option, values = VARIANT_OPTIONS.get(name, (None, (None,)))
        for value in values:
            n = (3, 64, 200)[checked % 3]
            checked += 1
            query = f"?method={name}&n={n}&scene=plot" + (f"&{option}={value}" if option else "")
            page.page.evaluate("(query) => specshadeExplorer.show(query)", query)
            shader = page.page.evaluate("specshadeExplorer.measured.max_rel_error")
            library = measure(name, n, **({option: value} if option else {}))["max_rel_error"]
            allowed = 5e-3 if name == "power-angle" else 0.1 * library + 1e-4
            assert abs(shader - library) <= allowed, (name, option, value, n, shader, library)
    assert checked == sum(
        len(VARIANT_OPTIONS.get(m, (None, (None,)))[1]) for m in runtime_method_names()
    )
    assert page.errors == [] and page.warnings == []


def test_the_readouts_show_the_library_record_at_the_nearest_measured_n(page, explorer):
    open_explorer(page, explorer, "?method=pow2-schlick&n=70&scene=teapot&squarings=2")
    record = page.page.evaluate("specshadeExplorer.record")
    nearest = min(EXPLORER_N, key=lambda value: abs(math.log(value / 70)))
    expected = measure("pow2-schlick", nearest, squarings=2)
    assert record["n"] == nearest == 64
    assert record["params"]["k"] == pytest.approx(expected["params"]["k"], rel=1e-12)
    assert record["max_rel_error"] == pytest.approx(expected["max_rel_error"], rel=1e-12)
    assert record["multiplications"] == expected["multiplications"]
    text = page.page.locator("#library-readout").text_content()
    assert f"{100 * expected['max_rel_error']:.3g} %" in text


@pytest.mark.parametrize(
    "query, fragment",
    [
        ("?method=nope", "valid methods are: exact, taylor"),
        ("?method=lut&n=600", "outside [1, 256]"),
        ("?scene=moon", "valid scenes are: teapot, spheres, plot"),
        ("?method=pow2-schlick&squarings=9", "squarings = '9' must be one of 0, 1, 2, 3, 4, 5"),
        ("?view=sideways", "valid views are: approximation, exact, error"),
    ],
)
def test_bad_url_values_name_the_valid_choices_and_fall_back(page, explorer, query, fragment):
    state = open_explorer(page, explorer, query)
    message = page.page.locator("#message")
    assert message.is_visible()
    assert fragment in message.text_content()
    assert page.errors == []
    assert state["method"] in ("pow2-schlick", "lut")


def test_method_names_in_the_url_ignore_case_and_separators(page, explorer):
    state = open_explorer(page, explorer, "?method=Pow2_Schlick&n=32")
    assert state["method"] == "pow2-schlick"
    assert not page.page.locator("#message").is_visible()


def test_the_controls_redraw_and_keep_the_url_in_step(page, explorer):
    open_explorer(page, explorer, "?method=exact&n=64&scene=teapot")
    before = explorer_frame(page)
    page.page.select_option("#method", "schlick")
    assert page.page.evaluate("specshadeExplorer.state.method") == "schlick"
    assert "method=schlick" in page.page.evaluate("location.search")
    after = explorer_frame(page)
    assert highlight_difference(after, before) > 0.05
    page.page.fill("#n", "8")
    page.page.dispatch_event("#n", "change")
    assert page.page.evaluate("specshadeExplorer.state.n") == 8
    assert "n=8" in page.page.evaluate("location.search")
    assert page.errors == []


def test_dragging_orbits_the_camera_and_the_reference_view_comes_back(page, explorer):
    open_explorer(page, explorer, "?method=pow2-schlick&n=64&scene=teapot")
    reference = explorer_frame(page)
    box = page.page.locator("#frame").bounding_box()
    page.page.mouse.move(box["x"] + 200, box["y"] + 150)
    page.page.mouse.down()
    page.page.mouse.move(box["x"] + 260, box["y"] + 140, steps=4)
    page.page.mouse.up()
    turned = explorer_frame(page)
    assert highlight_difference(turned, reference) > 1.0
    page.page.click("#reset-view")
    np.testing.assert_array_equal(explorer_frame(page), reference)
    assert page.errors == []


def test_the_spheres_frame_matches_the_software_renderer(page, explorer):
    from specshade.render.image import to_srgb8

    state = open_explorer(page, explorer, "?method=pow2-schlick&n=64&scene=spheres")
    image = explorer_frame(page)
    # The software renderer's frame without the labels (the page draws them as text).
    result = render(
        "spheres",
        "pow2-schlick",
        None,
        size=(image.shape[1], image.shape[0]),
        squarings=state["option"],
    )
    assert share_within(image, to_srgb8(result.linear), AGREEMENT_STEPS) >= AGREEMENT_SHARE


# --------------------------------------------------------------------------- three.js


@pytest.fixture(scope="module")
def three_build() -> Path:
    """three.js from npm (``package.json``), installed into the ignored ``node_modules``."""
    build = REPOSITORY / "node_modules" / "three" / "build"
    if not (build / "three.module.js").is_file():
        npm = shutil.which("npm")
        if npm is None:
            missing("npm is not installed: the three.js test needs three from npm")
        subprocess.run(
            [npm, "install", "--no-audit", "--no-fund", "--no-package-lock"],
            cwd=REPOSITORY,
            check=True,
            capture_output=True,
            timeout=300,
        )
    return build


def three_spec(n: float, k_s: float) -> tuple[dict, object]:
    """The teapot as three draws it and the scene the software renderer draws: the same
    camera, lights and diffuse colour; ``k_s`` for the software renderer's material."""
    from specshade.render.frame import resolve_frame, scene_geometry
    from specshade.render.gl_renderer import depth_range

    scene = load_scene("teapot")
    default = Material()
    scene = scene.with_material(Material(diffuse=default.diffuse, specular=(1, 1, 1), k_s=k_s))
    frame = resolve_frame(scene, TEAPOT_SIZE, "phong", "half-vector")
    geometry = scene_geometry(frame.scene)
    near, far = depth_range(frame.camera, frame.scene.bounds)
    camera = frame.camera
    spec = {
        "width": frame.width,
        "height": frame.height,
        "n": n,
        "positions": base64.b64encode(geometry.positions.astype("<f4").tobytes()).decode(),
        "normals": base64.b64encode(geometry.normals.astype("<f4").tobytes()).decode(),
        "triangles": base64.b64encode(geometry.triangles.astype("<u4").tobytes()).decode(),
        "diffuse": list(default.diffuse),
        "ambient": list(frame.scene.ambient),
        "background": list(frame.scene.background),
        "lights": [
            {
                "kind": light.kind,
                "vector": list(light.vector),
                "strength": list(np.multiply(light.color, light.intensity)),
            }
            for light in frame.lights
        ],
        "eye": list(camera.eye),
        "target": list(camera.target),
        "up": list(camera.up),
        "field_of_view": camera.field_of_view,
        "near": near,
        "far": far,
    }
    return spec, frame


@pytest.fixture(scope="module")
def three_page(browser, three_build, tmp_path_factory):
    """A page at a made-up origin whose every request is answered from disk: the test page,
    three's build, and each ``specshade shader --target three`` module asked for."""
    from specshade.codegen.three import three_patch

    opened = Page(browser)
    modules: dict[str, str] = {}
    harness = (Path(__file__).parent / "three_frame.html").read_text(encoding="utf-8")

    def answer(route):
        path = route.request.url.split("http://specshade.test", 1)[1]
        if path == "/":
            return route.fulfill(body=harness, content_type="text/html")
        if path.startswith("/three/"):
            file = three_build / path[len("/three/") :]
            if file.is_file():
                return route.fulfill(
                    body=file.read_text(encoding="utf-8"), content_type="text/javascript"
                )
        if path.startswith("/lobe/"):
            name = path[len("/lobe/") :].removesuffix(".js")
            method, _, n = name.rpartition("-")
            if name not in modules:
                modules[name] = three_patch(method, float(n))
            return route.fulfill(body=modules[name], content_type="text/javascript")
        return route.fulfill(status=404, body="not here")

    opened.page.route("http://specshade.test/**", answer)
    opened.page.goto("http://specshade.test/")
    opened.page.wait_for_function("window.threeReady === true", timeout=60_000)
    yield opened
    opened.close()


def three_frame(three_page, spec: dict, module: str | None) -> dict:
    return three_page.page.evaluate("([spec, module]) => drawFrame(spec, module)", [spec, module])


@pytest.mark.parametrize("method", ["exact", "pow2-schlick"])
def test_the_three_patch_matches_the_software_renderer(three_page, method):
    n = 64.0
    # three's MeshPhongMaterial: specular irradiance * F * (1/4) * (n/2 + 1)/pi * lobe with
    # F = 1 for a white specular colour, and lights measured so that a Lambertian surface
    # gets diffuse/pi: in the software renderer's units, k_s (n + 2)/8 * lobe * (N.L), its
    # energy-normalized highlight (n + 8)/8 * lobe * (N.L) with k_s = (n + 2)/(n + 8).
    spec, frame = three_spec(n, k_s=(n + 2) / (n + 8))
    drawn = three_frame(three_page, spec, f"/lobe/{method}-{n:g}.js")
    assert three_page.errors == [], three_page.errors
    assert drawn["shininess"] == n
    reference = render(frame.scene, method, n, size=TEAPOT_SIZE, normalize=True).srgb8
    image = frame_pixels(drawn)
    assert share_within(image, reference, AGREEMENT_STEPS) >= AGREEMENT_SHARE


def test_the_three_patch_replaces_threes_own_pow(three_page):
    n = 64.0
    spec, _ = three_spec(n, k_s=1.0)
    own = frame_pixels(three_frame(three_page, spec, None))
    exact = frame_pixels(three_frame(three_page, spec, f"/lobe/exact-{n:g}.js"))
    schlick = frame_pixels(three_frame(three_page, spec, f"/lobe/schlick-{n:g}.js"))
    # The exact lobe is three's own pow; Schlick's is not, and the patch shows it.
    assert share_within(exact, own, 1) >= 0.999
    assert highlight_difference(schlick, own) > 4 * highlight_difference(exact, own) + 0.05
    assert three_page.errors == []


def test_the_three_patch_fails_loudly_where_the_chunk_changed(three_page):
    module = f"/lobe/schlick-{8.0:g}.js"
    evaluate = three_page.page.evaluate
    message = evaluate("([m, c]) => patchChunk(m, c)", [module, "return pow( x, shininess );"])
    assert "holds 0 calls pow( dotNH, shininess )" in message
    twice = "pow(dotNH, shininess) + pow( dotNH ,shininess )"
    assert "holds 2 calls" in evaluate("([m, c]) => patchChunk(m, c)", [module, twice])
    spaced = "D = pow(  dotNH,shininess  );"
    assert evaluate("([m, c]) => patchChunk(m, c)", [module, spaced]) == "patched"


def test_the_three_chunk_still_holds_the_call_the_patch_replaces(three_build):
    """The installed three.js's bsdfs chunk: what the patch's regular expression must find."""
    import re

    from specshade.codegen.three import THREE_POW_PATTERN

    source = (three_build / "three.module.js").read_text(encoding="utf-8")
    if "D_BlinnPhong" not in source:
        source = (three_build / "three.core.js").read_text(encoding="utf-8")
    pattern = re.compile(THREE_POW_PATTERN.strip("/g").replace("\\\\", "\\"))
    chunk = source[source.index("float D_BlinnPhong") :][:400]
    assert len(pattern.findall(chunk)) == 1
