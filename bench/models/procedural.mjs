// Writes teapot.json, torus-knot.json and sphere.json beside this file: the front
// end's procedural built-ins (web/src/rendering/procedural.ts, same parameters), welded at
// the page's tolerance like a loaded file, as three.js BufferGeometry JSON with
// positions rounded to 5 decimals.  Run from the repo root: node bench/models/procedural.mjs
import { writeFileSync } from 'node:fs';
import { dirname, join } from 'node:path';
import { fileURLToPath, pathToFileURL } from 'node:url';

const here = dirname(fileURLToPath(import.meta.url));
const three = join(here, '..', '..', 'web', 'node_modules', 'three');
const { SphereGeometry, TorusKnotGeometry, BufferGeometry, BufferAttribute } = await import(pathToFileURL(join(three, 'build', 'three.module.js')));
const { TeapotGeometry } = await import(pathToFileURL(join(three, 'examples', 'jsm', 'geometries', 'TeapotGeometry.js')));
const { mergeVertices } = await import(pathToFileURL(join(three, 'examples', 'jsm', 'utils', 'BufferGeometryUtils.js')));

const WELD_TOLERANCE = 1e-4; // web/src/rendering/loaders.ts
const models = {
  teapot: new TeapotGeometry(0.8, 16),
  'torus-knot': new TorusKnotGeometry(0.6, 0.2, 256, 32),
  sphere: new SphereGeometry(1, 128, 64),
};
for (const [name, raw] of Object.entries(models)) {
  const plain = new BufferGeometry();
  plain.setAttribute('position', new BufferAttribute(raw.getAttribute('position').array.slice(), 3));
  plain.setIndex(raw.getIndex() ? Array.from(raw.getIndex().array) : null);
  const welded = mergeVertices(plain, WELD_TOLERANCE);
  const position = Array.from(welded.getAttribute('position').array, (v) => Math.round(v * 1e5) / 1e5);
  const json = {
    metadata: { version: 4.7, type: 'BufferGeometry', generator: 'bench/models/procedural.mjs' },
    type: 'BufferGeometry',
    data: {
      attributes: { position: { itemSize: 3, type: 'Float32Array', array: position, normalized: false } },
      index: { type: 'Uint32Array', array: Array.from(welded.getIndex().array) },
    },
  };
  writeFileSync(join(here, `${name}.json`), JSON.stringify(json));
  console.log(name, welded.getAttribute('position').count, 'vertices', welded.getIndex().count / 3, 'triangles');
}
