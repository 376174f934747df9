import { MeshLambertMaterial, MeshStandardMaterial, ShaderLib } from 'three';
import { describe, expect, it } from 'vitest';
import {
  DISPLACEMENT_LINE,
  createDisplacementMaterial,
  createDisplacementUniforms,
  hashString,
  programKey,
  spliceDisplacement,
} from './shaders';

// A snippet shaped like the server's (shapebreeder/expr/glsl.py three_snippet).
const GLSL = `uniform float sbTime;
uniform float sbAmplitude;
uniform float sbMaxDisplacement;
float sb_f0(float x, float y, float z, float t) { return sin((y * t)); }
vec3 sb_displacement(vec3 p, vec3 n, float t, float amplitude, float max_displacement) {
  vec3 d = amplitude * vec3(sb_f0(p.x, p.y, p.z, t));
  return clamp(d, -max_displacement, max_displacement);
}
`;

function fakeShader(): { uniforms: Record<string, unknown>; vertexShader: string } {
  return { uniforms: {}, vertexShader: ShaderLib.standard.vertexShader };
}

describe('spliceDisplacement', () => {
  it('puts the declarations before main and the displacement after begin_vertex', () => {
    const spliced = spliceDisplacement(ShaderLib.standard.vertexShader, GLSL);
    const declarations = spliced.indexOf('vec3 sb_displacement(');
    const main = spliced.indexOf('void main() {');
    const begin = spliced.indexOf('#include <begin_vertex>');
    const line = spliced.indexOf(DISPLACEMENT_LINE);
    expect(declarations).toBeGreaterThan(-1);
    expect(declarations).toBeLessThan(main);
    expect(line).toBe(begin + '#include <begin_vertex>\n'.length);
    expect(spliced.split(DISPLACEMENT_LINE)).toHaveLength(2);
  });

  it('keeps dollar signs in the declarations literally', () => {
    const spliced = spliceDisplacement('void main() {\n#include <begin_vertex>\n}', '// $& $1 $$');
    expect(spliced).toContain('// $& $1 $$\nvoid main() {');
  });

  it('refuses a shader without the markers', () => {
    expect(() => spliceDisplacement('void main(){}', GLSL)).toThrow(/begin_vertex/);
  });
});

describe('hashString and programKey', () => {
  it('is stable and tells different genomes apart', () => {
    expect(hashString(GLSL)).toBe(hashString(`${GLSL}`));
    expect(hashString(GLSL)).not.toBe(hashString(GLSL.replace('sin', 'cos')));
    expect(hashString('a')).not.toBe(hashString('b'));
    expect(programKey(GLSL)).toMatch(/^shapebreeder-[0-9a-f]+$/);
  });
});

describe('createDisplacementMaterial', () => {
  it('is the flat-shaded standard material the design asks for', () => {
    const material = createDisplacementMaterial(GLSL, createDisplacementUniforms());
    expect(material).toBeInstanceOf(MeshStandardMaterial);
    expect(material.flatShading).toBe(true);
    expect((material as MeshStandardMaterial).roughness).toBe(0.6);
    expect(material.color.getHex()).toBe(0xd8d8d8);
  });

  it('is diffuse only where a software rasteriser draws, with its own programs', () => {
    const uniforms = createDisplacementUniforms();
    const lambert = createDisplacementMaterial(GLSL, uniforms, 'lambert');
    expect(lambert).toBeInstanceOf(MeshLambertMaterial);
    expect(lambert.flatShading).toBe(true);
    expect(lambert.color.getHex()).toBe(0xd8d8d8);
    const shader = { uniforms: {}, vertexShader: ShaderLib.lambert.vertexShader };
    lambert.onBeforeCompile(shader as never, undefined as never);
    expect(shader.vertexShader).toContain(DISPLACEMENT_LINE);
    expect(lambert.customProgramCacheKey()).not.toBe(createDisplacementMaterial(GLSL, uniforms).customProgramCacheKey());
  });

  it('shares one set of uniform objects across materials', () => {
    const uniforms = createDisplacementUniforms();
    expect(uniforms.sbTime.value).toBe(0);
    expect(uniforms.sbAmplitude.value).toBe(1);
    expect(uniforms.sbMaxDisplacement.value).toBe(5);
    const shaders = [GLSL, GLSL.replace('sin', 'cos')].map((glsl) => {
      const shader = fakeShader();
      const material = createDisplacementMaterial(glsl, uniforms);
      // onBeforeCompile's renderer argument is unused by ours.
      material.onBeforeCompile(shader as never, undefined as never);
      return shader;
    });
    for (const shader of shaders) {
      expect(shader.uniforms['sbTime']).toBe(uniforms.sbTime);
      expect(shader.uniforms['sbAmplitude']).toBe(uniforms.sbAmplitude);
      expect(shader.uniforms['sbMaxDisplacement']).toBe(uniforms.sbMaxDisplacement);
      expect(shader.vertexShader).toContain(DISPLACEMENT_LINE);
    }
    expect(shaders[1]!.vertexShader).toContain('return cos((y * t));');
  });

  it('gives different genomes different program cache keys', () => {
    const uniforms = createDisplacementUniforms();
    const a = createDisplacementMaterial(GLSL, uniforms);
    const b = createDisplacementMaterial(GLSL.replace('sin', 'cos'), uniforms);
    const c = createDisplacementMaterial(GLSL, uniforms);
    expect(a.customProgramCacheKey()).not.toBe(b.customProgramCacheKey());
    expect(a.customProgramCacheKey()).toBe(c.customProgramCacheKey());
  });
});
