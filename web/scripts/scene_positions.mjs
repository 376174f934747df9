// The vertices three.js makes of an Object-format scene, merged as the page merges
// them (web/src/rendering/models.ts mergeMeshes: each mesh's geometry in its world
// matrix, in traverse order). Reads the JSON on stdin, writes the positions as JSON.
import { ObjectLoader } from 'three';

let text = '';
for await (const chunk of process.stdin) text += chunk;
const root = new ObjectLoader().parse(JSON.parse(text));
root.updateMatrixWorld(true);
const positions = [];
root.traverse((object) => {
  if (!object.isMesh) return;
  const geometry = object.geometry.clone().applyMatrix4(object.matrixWorld);
  positions.push(...geometry.getAttribute('position').array);
});
process.stdout.write(JSON.stringify(positions));
