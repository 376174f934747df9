import { Bone, BoxGeometry, BufferAttribute, BufferGeometry, Group, Mesh, Skeleton, SkinnedMesh, SphereGeometry, Uint16BufferAttribute, Vector3 } from 'three';
import { describe, expect, it } from 'vitest';
import { ModelFileError, WELD_TOLERANCE, formatOf, objText, parseModel, preparedGeometry } from './loaders';
import { modelJson, whyNotShareable } from '../data/modelJson';
import { MODEL_EXTENT, geometryFromJson } from './models';
import { PROCEDURAL_MODELS, proceduralGeometry } from './procedural';

function size(geometry: BufferGeometry): Vector3 {
  geometry.computeBoundingBox();
  return geometry.boundingBox!.getSize(new Vector3());
}

const TETRAHEDRON_OBJ = `# a tetrahedron with per-face normals
v 0 0 0
v 1 0 0
v 0 1 0
v 0 0 1
vn 0 0 -1
vn 0 -1 0
vn -1 0 0
vn 1 1 1
f 1//1 3//1 2//1
f 1//2 2//2 4//2
f 1//3 4//3 3//3
f 2//4 3//4 4//4
`;

describe('formatOf', () => {
  it('knows the formats by extension, in any case', () => {
    expect(formatOf('a.GLB')).toBe('glb');
    expect(formatOf('model.v2.obj')).toBe('obj');
    expect(formatOf('three.json')).toBe('json');
    expect(formatOf('notes.txt')).toBeNull();
    expect(formatOf('no-extension')).toBeNull();
  });
});

describe('preparedGeometry', () => {
  it('welds split corners, keeps only position and normal, and normalises', async () => {
    const geometry = preparedGeometry(await parseModel(TETRAHEDRON_OBJ, 'obj'));
    // OBJLoader gives 12 corners (3 per face); welded, the tetrahedron has 4.
    expect(geometry.getAttribute('position').count).toBe(4);
    expect(geometry.getIndex()!.count).toBe(12);
    expect(Object.keys(geometry.attributes).sort()).toEqual(['normal', 'position']);
    expect(Math.max(...size(geometry).toArray())).toBeCloseTo(MODEL_EXTENT, 5);
  });

  it('merges meshes with their world transforms', () => {
    const root = new Group();
    const left = new Mesh(new BoxGeometry(1, 1, 1));
    left.position.set(-4, 0, 0);
    const right = new Mesh(new BoxGeometry(1, 1, 1));
    right.position.set(4, 0, 0);
    right.scale.setScalar(2);
    const parent = new Group();
    parent.rotation.z = Math.PI / 2;
    parent.add(right);
    root.add(left, parent);
    const geometry = preparedGeometry(root);
    // The left box spans x -4.5..-3.5; the right one, doubled and turned onto the y
    // axis, x -1..1 and y 3..5: together 5.5 × 5.5 × 2.
    const extent = size(geometry);
    expect(extent.x / extent.y).toBeCloseTo(1, 5);
    expect(extent.z / extent.x).toBeCloseTo(2 / 5.5, 5);
    // Each box's 24 split corners weld into 8.
    expect(geometry.getAttribute('position').count).toBe(16);
  });

  it('keeps a mirrored part (negative scale) facing out', () => {
    // Found from outside: a node scaled (-1, 1, 1) came out inside out.
    const signedVolume = (geometry: BufferGeometry): number => {
      const position = geometry.getAttribute('position');
      const index = geometry.getIndex()!;
      const [a, b, c] = [new Vector3(), new Vector3(), new Vector3()];
      let volume = 0;
      for (let i = 0; i < index.count; i += 3) {
        a.fromBufferAttribute(position, index.getX(i));
        b.fromBufferAttribute(position, index.getX(i + 1));
        c.fromBufferAttribute(position, index.getX(i + 2));
        volume += a.dot(b.cross(c)) / 6;
      }
      return volume;
    };
    const one = preparedGeometry(new Mesh(new BoxGeometry(1, 1, 1)));
    const root = new Group();
    const left = new Mesh(new BoxGeometry(1, 1, 1));
    left.position.x = -2;
    const mirrored = new Mesh(new BoxGeometry(1, 1, 1));
    mirrored.position.x = 2;
    mirrored.scale.set(-1, 1, 1);
    root.add(left, mirrored);
    const both = preparedGeometry(root);
    // Both boxes outward: the pair's volume is positive, the sum of the two (each a
    // fifth of the width of the normalised pair, so 1/125 of a lone box's volume).
    expect(signedVolume(one)).toBeGreaterThan(0);
    expect(signedVolume(both)).toBeCloseTo((2 * signedVolume(one)) / 125, 3);
  });

  it('takes a skinned mesh in its rest pose, whatever its bones do', () => {
    const geometry = new BoxGeometry(1, 2, 3);
    const count = geometry.getAttribute('position').count;
    geometry.setAttribute('skinIndex', new Uint16BufferAttribute(new Uint16Array(count * 4), 4));
    geometry.setAttribute('skinWeight', new BufferAttribute(new Float32Array(count * 4).fill(0.25), 4));
    const bone = new Bone();
    const mesh = new SkinnedMesh(geometry);
    mesh.add(bone);
    mesh.bind(new Skeleton([bone]));
    bone.rotation.x = Math.PI / 2;
    bone.position.set(5, 0, 0);
    const extent = size(preparedGeometry(mesh));
    expect(extent.toArray().map((v) => v / extent.z)).toEqual([1 / 3, 2 / 3, 1].map((v) => expect.closeTo(v, 5)));
  });

  it('reads a bare STL-like triangle soup and a non-indexed geometry', () => {
    const soup = new BoxGeometry(2, 1, 1).toNonIndexed();
    soup.deleteAttribute('normal');
    soup.deleteAttribute('uv');
    expect(preparedGeometry(soup).getAttribute('position').count).toBe(8);
  });

  it('closes UV seams of a sphere within the weld tolerance', () => {
    const sphere = new SphereGeometry(1, 16, 8);
    const welded = preparedGeometry(sphere);
    // 17 × 9 grid points; the seam column and the pole rows collapse.
    expect(welded.getAttribute('position').count).toBe(16 * 7 + 2);
    expect(WELD_TOLERANCE).toBeLessThan(1e-3);
  });

  it('leaves out vertices no triangle uses, which would stretch the box it is normalised by', () => {
    // Found from outside: one stray vertex far away made the model a speck.
    const geometry = new BufferGeometry();
    geometry.setAttribute('position', new BufferAttribute(new Float32Array([0, 0, 0, 1, 0, 0, 0, 1, 0, 1e6, 1e6, 1e6, 0, 0, 1]), 3));
    geometry.setIndex([0, 1, 2, 0, 1, 4, 0, 2, 4, 1, 2, 4]);
    const prepared = preparedGeometry(geometry);
    expect(prepared.getAttribute('position').count).toBe(4);
    expect(Math.max(...size(prepared).toArray())).toBeCloseTo(MODEL_EXTENT, 5);
  });

  it.each([
    ['far from the origin for its size', 1000, 1e-2, /from the origin/],
    ['too large for float32 arithmetic', 0, 1e30, /beyond/],
  ])('refuses a model %s', (_, offset, scale, message) => {
    const geometry = new BufferGeometry();
    const corners = [0, 0, 0, 1, 0, 0, 0, 1, 0, 0, 0, 1].map((v) => offset + scale * v);
    geometry.setAttribute('position', new BufferAttribute(new Float32Array(corners), 3));
    geometry.setIndex([0, 1, 2, 0, 1, 3, 0, 2, 3, 1, 2, 3]);
    expect(() => preparedGeometry(geometry)).toThrow(message);
  });

  it.each([
    ['points only', () => new Group().add(new Mesh(new BufferGeometry()))],
    ['a flat dot', () => new Mesh(dot())],
  ])('refuses %s with a readable message', (_, make) => {
    expect(() => preparedGeometry(make())).toThrow(ModelFileError);
  });
});

function dot(): BufferGeometry {
  const geometry = new BufferGeometry();
  geometry.setAttribute('position', new BufferAttribute(new Float32Array(9), 3));
  return geometry;
}

describe('parseModel', () => {
  it('reads an ASCII STL, a PLY and both kinds of three.js JSON', async () => {
    const stl = `solid t\nfacet normal 0 0 1\nouter loop\nvertex 0 0 0\nvertex 1 0 0\nvertex 0 1 0\nendloop\nendfacet\nendsolid t\n`;
    expect(preparedGeometry(await parseModel(stl, 'stl')).getAttribute('position').count).toBe(3);
    const ply = `ply\nformat ascii 1.0\nelement vertex 3\nproperty float x\nproperty float y\nproperty float z\nelement face 1\nproperty list uchar int vertex_indices\nend_header\n0 0 0\n1 0 0\n0 0 2\n3 0 1 2\n`;
    expect(size(preparedGeometry(await parseModel(ply, 'ply'))).z).toBeCloseTo(MODEL_EXTENT, 5);
    const box = new BoxGeometry(1, 2, 3);
    expect(preparedGeometry(await parseModel(JSON.stringify(box.toJSON()), 'json')).getAttribute('position').count).toBe(8);
    expect(preparedGeometry(await parseModel(JSON.stringify(new Mesh(box).toJSON()), 'json')).getAttribute('position').count).toBe(8);
  });

  it('reads OBJ comments after a statement, and names a face’s missing vertex', async () => {
    const obj = 'v 0 0 0 # origin\nv 1 0 0\nv 0 1 0\nv 0 0 1\nf 1 2 3 # base\nf -4 -3 -1\nf 1 3 4\nf 2 3 4\n';
    expect(preparedGeometry(await parseModel(obj, 'obj')).getAttribute('position').count).toBe(4);
    expect(() => objText('v 0 0 0\nv 1 0 0\nv 0 1 0\nf 1 2 9\n')).toThrow(/line 4 names vertex 9, but 3 vertices come before it/);
    expect(() => objText('v 0 0 0\nf 1 2 -3\n')).toThrow(ModelFileError);
    expect(objText('v 0 0 0\nv 1 0 0\nv 0 1 0\nf 1 2 \\\n3\n')).toContain('f 1 2 3');
  });

  it('says a binary STL is cut short when its header counts more triangles than it holds', async () => {
    const header = new ArrayBuffer(84 + 50);
    new DataView(header).setUint32(80, 1_000_000_000, true);
    await expect(parseModel(header, 'stl')).rejects.toThrow(/1,000,000,000 triangles but holds 1/);
  });

  it('refuses a .gltf whose buffers are other files without asking for them', async () => {
    const gltf = JSON.stringify({
      asset: { version: '2.0' },
      buffers: [{ uri: 'skinned.bin', byteLength: 36 }],
      images: [{ uri: 'data:image/png;base64,AAAA' }],
    });
    await expect(parseModel(gltf, 'gltf')).rejects.toThrow(/refers to other files \(“skinned\.bin”\)/);
    await expect(parseModel(new TextEncoder().encode(gltf).buffer, 'gltf')).rejects.toThrow(/skinned\.bin/);
  });

  it('says a picture renamed .obj is not text, and OBJ text renamed .stl is not an STL', async () => {
    const png = new Uint8Array([0x89, 0x50, 0x4e, 0x47, 0x0d, 0x0a, 0x1a, 0x0a, 0, 0, 0, 13, 0x49, 0x48, 0x44, 0x52]).buffer;
    await expect(parseModel(png, 'obj')).rejects.toThrow(/not a text file, so not an OBJ/);
    const obj = new TextEncoder().encode('# a cube\n' + 'v 0 0 0\nv 1 0 0\nv 0 1 0\n'.repeat(8) + 'f 1 2 3\n').buffer;
    await expect(parseModel(obj, 'stl')).rejects.toThrow(/text but not an ASCII STL/);
  });

  it('reads STL as Z up, as printers and our own STL export write it', async () => {
    const stl = `solid t\nfacet normal 0 -1 0\nouter loop\nvertex 0 0 0\nvertex 1 0 0\nvertex 0 0 2\nendloop\nendfacet\nendsolid t\n`;
    const extent = size(preparedGeometry(await parseModel(stl, 'stl')));
    expect(extent.y).toBeCloseTo(MODEL_EXTENT, 5); // its height, 2 along the file's z
    expect(extent.z).toBeCloseTo(0, 5);
  });

  it('refuses a PLY of points alone, which had become made-up triangles', async () => {
    const cloud = `ply\nformat ascii 1.0\nelement vertex 3\nproperty float x\nproperty float y\nproperty float z\nend_header\n0 0 0\n1 0 0\n0 1 0\n`;
    await expect(parseModel(new TextEncoder().encode(cloud).buffer, 'ply')).rejects.toThrow(/no faces, only points/);
  });

  it('says a file that is not a GLB is not one, and a binary file read as OBJ text is not text', async () => {
    const stl = new TextEncoder().encode('Exported from Blender\0\0\0' + ' '.repeat(80)).buffer;
    await expect(parseModel(stl, 'glb')).rejects.toThrow(/not a GLB file/);
    await expect(parseModel('glTF\u0002\u0000\u0000\u0000', 'obj')).rejects.toThrow(/not a text file, so not an OBJ/);
  });

  it('explains JSON that is not a three.js model', async () => {
    await expect(parseModel('{"hello": 1}', 'json')).rejects.toThrow(/not a three.js model/);
    await expect(parseModel('{ nope', 'json')).rejects.toThrow(/not JSON/);
  });
});

describe('procedural models', () => {
  it.each(PROCEDURAL_MODELS.map((m) => m.id))('%s is welded and normalised', async (id) => {
    const geometry = await proceduralGeometry(id);
    expect(Math.max(...size(geometry).toArray())).toBeCloseTo(MODEL_EXTENT, 4);
    expect(geometry.getAttribute('uv')).toBeUndefined();
    expect(geometry.getAttribute('normal')).toBeDefined();
  });
});

describe('modelJson', () => {
  it('is Object format 4 that reads back to the same shape, rounded', () => {
    const geometry = preparedGeometry(new SphereGeometry(1, 12, 6));
    const { json, bytes } = modelJson(geometry);
    expect((json['metadata'] as { type: string }).type).toBe('Object');
    expect(bytes).toBe(JSON.stringify(json).length);
    const back = geometryFromJson(json);
    const a = geometry.getAttribute('position');
    const b = back.getAttribute('position');
    expect(b.count).toBe(a.count);
    for (let i = 0; i < a.count; i++) expect(Math.abs(a.getY(i) - b.getY(i))).toBeLessThan(1e-4);
    const text = JSON.stringify(json);
    expect(text).not.toMatch(/\d\.\d{6,}/);
  });

  it('carries the file’s own units, so the engines’ shaders can be used on the original', async () => {
    // A tetrahedron 2 across in x, centred at (1000, -500, 30) before normalising.
    const obj = 'v 999 -500 30\nv 1001 -500 30\nv 1000 -499.5 30\nv 1000 -500 30.5\nf 1 2 3\nf 1 2 4\nf 1 3 4\nf 2 3 4\n';
    const geometry = preparedGeometry(await parseModel(obj, 'obj'));
    const { json } = modelJson(geometry);
    const stored = (json['geometries'] as { userData?: { source?: { centre: number[]; extent: number } } }[])[0]!;
    expect(stored.userData?.source?.extent).toBeCloseTo(2, 5);
    expect(stored.userData?.source?.centre.map((v) => Math.round(v * 100) / 100)).toEqual([1000, -499.75, 30.25]);
    expect(Math.max(...size(geometryFromJson(json)).toArray())).toBeCloseTo(MODEL_EXTENT, 3); // the shape itself normalised
  });

  it('names the server’s vertex limit', () => {
    const big = new BufferGeometry();
    big.setAttribute('position', new BufferAttribute(new Float32Array(3 * 500_001), 3));
    expect(whyNotShareable(big)).toMatch(/500,001 vertices; the server takes at most 500,000/);
    expect(() => modelJson(big)).toThrow(/at most 500,000/);
  });
});
