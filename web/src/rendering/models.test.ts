import { BoxGeometry, BufferGeometry, Float32BufferAttribute, Group, Mesh, Vector3 } from 'three';
import { describe, expect, it } from 'vitest';
import { MODEL_EXTENT, geometryFromJson, mergeMeshes, normaliseGeometry } from './models';

function extent(geometry: BufferGeometry): { size: Vector3; centre: Vector3 } {
  geometry.computeBoundingBox();
  const box = geometry.boundingBox!;
  return { size: box.getSize(new Vector3()), centre: box.getCenter(new Vector3()) };
}

describe('normaliseGeometry', () => {
  it('centres the box at the origin and makes the largest extent 10', () => {
    const geometry = new BoxGeometry(2, 4, 1).translate(3, -7, 11);
    normaliseGeometry(geometry);
    const { size, centre } = extent(geometry);
    expect(centre.length()).toBeLessThan(1e-6);
    expect(size.y).toBeCloseTo(MODEL_EXTENT, 6);
    expect(size.x).toBeCloseTo(5, 6);
    expect(size.z).toBeCloseTo(2.5, 6);
  });

  it('rejects a model with no extent', () => {
    const flat = new BufferGeometry();
    flat.setAttribute('position', new Float32BufferAttribute([1, 1, 1, 1, 1, 1, 1, 1, 1], 3));
    expect(() => normaliseGeometry(flat)).toThrow(/no extent/);
  });
});

describe('mergeMeshes', () => {
  it('merges every mesh in world space into one indexed geometry', () => {
    const group = new Group();
    const a = new Mesh(new BoxGeometry(1, 1, 1));
    const b = new Mesh(new BoxGeometry(1, 1, 1).toNonIndexed());
    b.position.set(10, 0, 0);
    group.add(a, b);
    group.position.set(0, 5, 0);
    const merged = mergeMeshes(group);
    expect(merged.getIndex()).not.toBeNull();
    expect(merged.getAttribute('position').count).toBe(24 + 36);
    expect(merged.getAttribute('normal').count).toBe(24 + 36);
    expect(Object.keys(merged.attributes).sort()).toEqual(['normal', 'position']);
    const { size, centre } = extent(merged);
    expect(size.x).toBeCloseTo(11, 6);
    expect(centre.y).toBeCloseTo(5, 6);
  });

  it('needs a mesh', () => {
    expect(() => mergeMeshes(new Group())).toThrow(/no mesh/);
  });
});

describe('geometryFromJson', () => {
  it('reads three.js Object JSON (as the server stores models) and normalises it', () => {
    const mesh = new Mesh(new BoxGeometry(0.5, 1.8, 0.3));
    mesh.position.set(0, 0.9, 0);
    const json: unknown = JSON.parse(JSON.stringify(mesh.toJSON()));
    const geometry = geometryFromJson(json);
    const { size, centre } = extent(geometry);
    expect(centre.length()).toBeLessThan(1e-6);
    expect(Math.max(size.x, size.y, size.z)).toBeCloseTo(MODEL_EXTENT, 6);
    expect(geometry.getIndex()?.count).toBe(36);
  });

  it('says so when the JSON is not a model', () => {
    expect(() => geometryFromJson({ metadata: { type: 'Object' }, object: { type: 'Group' } })).toThrow(
      /no mesh/,
    );
    expect(() => geometryFromJson(null)).toThrow(/not valid three.js JSON/);
  });
});
