r"""A lobe for three.js: an ``onBeforeCompile`` patch of ``MeshPhongMaterial``.

three.js shades ``MeshPhongMaterial`` with the Blinn-Phong BRDF of its ``bsdfs`` shader
chunk, whose distribution term is

.. code-block:: glsl

    float D_BlinnPhong( const in float shininess, const in float dotNH ) {
        return RECIPROCAL_PI * ( shininess * 0.5 + 1.0 ) * pow( dotNH, shininess );
    }

:func:`three_patch` writes an ES module that replaces ``pow( dotNH, shininess )`` there by
specshade's lobe at a fixed ``n`` (:func:`specshade.codegen.shader_source` in GLSL ES 3.00,
the language of three's WebGL 2 renderer), and sets the material's ``shininess`` to ``n``
so that three's normalization $(n/2 + 1)/\pi$ stays that of the lobe's exponent. The patch
looks for the call with any spacing, exactly once, in the chunk of the three.js it runs
with, and throws an ``Error`` naming what it did not find where three's chunk text has
changed: a patch that silently did nothing would show three's ``pow`` as the method's.

Usage (``specshade shader --target three --method pow2-schlick --n 64 --out lobe.js``):

.. code-block:: javascript

    import { MeshPhongMaterial } from "three";
    import { applySpecshadeLobe } from "./lobe.js";
    const material = applySpecshadeLobe(new MeshPhongMaterial({ color: 0x8c5a40 }));

The module imports ``ShaderChunk`` from ``"three"`` (an import map or a bundler resolves it).
"""

from __future__ import annotations

import json

from ..lobes import canonical_name
from . import shader_source

__all__ = ["TARGETS", "THREE_CHUNK", "THREE_INCLUDE", "three_patch"]

TARGETS = ("three",)
THREE_CHUNK = "bsdfs"
THREE_INCLUDE = "#include <bsdfs>"
# The call to replace, as a JavaScript regular expression: any spacing inside the call.
THREE_POW_PATTERN = r"/pow\(\s*dotNH\s*,\s*shininess\s*\)/g"

_MODULE = """\
// specshade {method}, n = {n}: its lobe in three.js's MeshPhongMaterial.
// Replaces pow( dotNH, shininess ) in D_BlinnPhong (three's {chunk} chunk) by spec_lobe( dotNH ),
// and sets the material's shininess to {n}, the exponent the lobe was written for.
//
//   import {{ MeshPhongMaterial }} from "three";
//   import {{ applySpecshadeLobe }} from "./this-file.js";
//   const material = applySpecshadeLobe(new MeshPhongMaterial({{ color: 0x8c5a40 }}));
import {{ ShaderChunk }} from "three";

export const SPECSHADE_METHOD = {method_json};
export const SPECSHADE_N = {n_json};
// specshade.shader_source({method_json}, {n_json}, language="glsl",
//                         version="300 es"{options_text})
export const SPECSHADE_LOBE_GLSL = {code_json};

const BLINN_PHONG_POW = {pattern};
const INCLUDE = {include_json};

// The chunk with the lobe in place of three's pow; throws where the chunk's text changed.
export function patchBlinnPhongChunk(chunk) {{
  const found = (chunk.match(BLINN_PHONG_POW) || []).length;
  if (found !== 1) {{
    throw new Error(
      `specshade: three.js's ${{INCLUDE}} chunk holds ${{found}} calls pow( dotNH, shininess ), ` +
      "not 1: its Blinn-Phong term changed, and the specshade lobe cannot replace it");
  }}
  return SPECSHADE_LOBE_GLSL + "\\n" + chunk.replace(BLINN_PHONG_POW, "spec_lobe( dotNH )");
}}

export function applySpecshadeLobe(material) {{
  if (!material || material.isMeshPhongMaterial !== true) {{
    throw new TypeError("specshade: applySpecshadeLobe takes a MeshPhongMaterial");
  }}
  const patched = patchBlinnPhongChunk(ShaderChunk.{chunk});  // fails now, not at compile time
  const previous = material.onBeforeCompile;
  const previousKey = material.customProgramCacheKey;
  material.shininess = SPECSHADE_N;
  material.onBeforeCompile = function (shader, renderer) {{
    previous.call(this, shader, renderer);
    if (!shader.fragmentShader.includes(INCLUDE)) {{
      throw new Error(`specshade: the MeshPhongMaterial fragment shader has no ${{INCLUDE}}`);
    }}
    shader.fragmentShader = shader.fragmentShader.replace(INCLUDE, patched);
  }};
  // three caches programs by this key: one program per method and exponent.
  material.customProgramCacheKey = function () {{
    return `specshade:${{SPECSHADE_METHOD}}:${{SPECSHADE_N}}:` + previousKey.call(this);
  }};
  material.needsUpdate = true;
  return material;
}}
"""


def three_patch(method: str, n, **options) -> str:
    """An ES module that patches a three.js ``MeshPhongMaterial`` with ``method``'s lobe.

    Parameters
    ----------
    method
        A name from :func:`specshade.method_names` (any spelling it accepts).
    n
        The exponent, baked into the lobe and set as the material's ``shininess``.
    **options
        The method's own options, as for :func:`specshade.specular`.

    Returns
    -------
    str
        JavaScript: ``applySpecshadeLobe(material)``, ``patchBlinnPhongChunk(chunk)`` and the
        constants ``SPECSHADE_METHOD``, ``SPECSHADE_N``, ``SPECSHADE_LOBE_GLSL``.

    Raises
    ------
    ValueError
        For an unknown method or option, or an ``n`` outside the method's range (as
        :func:`specshade.codegen.shader_source`).

    Examples
    --------
    >>> module = three_patch("schlick", 8)
    >>> "export function applySpecshadeLobe(material)" in module
    True
    """
    code = shader_source(method, n, language="glsl", version="300 es", **options)
    method = canonical_name(method)
    n_value = float(n)
    n_text = f"{n_value:g}"
    options_text = "".join(f", {key}={value!r}" for key, value in options.items())
    return _MODULE.format(
        method=method,
        n=n_text,
        chunk=THREE_CHUNK,
        method_json=json.dumps(method),
        n_json=json.dumps(int(n_value) if n_value.is_integer() else n_value),
        options_text=options_text,
        code_json=json.dumps(code),
        pattern=THREE_POW_PATTERN,
        include_json=json.dumps(THREE_INCLUDE),
    )
