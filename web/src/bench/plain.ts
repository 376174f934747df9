// bench/render.py's baseline: the app's model drawn nine times in nine scissored
// viewports by plain three.js, one material with a fixed trivial displacement, no
// compile checks, overlays or queries. Built from web/bench.html with the same three.
// The canvas takes ?width=&height= (CSS pixels), to match the app's canvas.
import {
  Color,
  DirectionalLight,
  HemisphereLight,
  Mesh,
  PerspectiveCamera,
  Scene,
  WebGLRenderer,
} from 'three';
import { geometryFromJson } from '../rendering/models';
import { probeRenderer, qualityFor } from '../rendering/renderQuality';
import { createSurfaceMaterial } from '../rendering/shaders';

declare global {
  interface Window {
    __bench: { ready: boolean; frames: number; error: string | null };
  }
}

const hooks = { ready: false, frames: 0, error: null as string | null };
window.__bench = hooks;

async function main(): Promise<void> {
  const query = new URLSearchParams(location.search);
  const width = Number(query.get('width') ?? innerWidth);
  const height = Number(query.get('height') ?? innerHeight);
  const canvas = document.getElementById('view') as HTMLCanvasElement;
  canvas.style.display = 'block';
  canvas.style.width = `${width}px`;
  canvas.style.height = `${height}px`;
  document.body.style.margin = '0';

  // The app's choice (rendering/grid.ts), so (a) and (b) draw the same samples.
  const quality = qualityFor(probeRenderer());
  const renderer = new WebGLRenderer({ canvas, antialias: quality.antialias });
  renderer.setPixelRatio(Math.min(devicePixelRatio, quality.maxPixelRatio));
  renderer.setSize(width, height, false);
  renderer.setScissorTest(true);
  renderer.setClearColor(new Color(0x3b3f45));

  const response = await fetch('/api/models/human');
  const geometry = geometryFromJson(((await response.json()) as { model: unknown }).model);
  const time = { value: 0 };
  const material = createSurfaceMaterial(quality.shading);
  material.onBeforeCompile = (shader) => {
    shader.uniforms['sbTime'] = time;
    shader.vertexShader = shader.vertexShader
      .replace('void main() {', 'uniform float sbTime;\nvoid main() {')
      .replace('#include <begin_vertex>', '#include <begin_vertex>\ntransformed += 0.3 * sin(transformed.y + sbTime);');
  };

  const scene = new Scene();
  scene.add(new HemisphereLight(0xdde4ee, 0x1c1a18, 0.9));
  const light = new DirectionalLight(0xfff8ee, 2.0);
  light.position.set(-18, 14, 27);
  scene.add(light);
  const mesh = new Mesh(geometry, material);
  mesh.frustumCulled = false;
  scene.add(mesh);

  const w = Math.floor(width / 3);
  const h = Math.floor(height / 3);
  const camera = new PerspectiveCamera(35, w / h, 0.1, 1000);
  camera.position.set(5, 4, 20);
  camera.lookAt(0, 0, 0);

  const start = performance.now();
  const frame = (now: number) => {
    time.value = (now - start) / 1000;
    for (let row = 0; row < 3; row++) {
      for (let column = 0; column < 3; column++) {
        const y = height - (row + 1) * h;
        renderer.setViewport(column * w, y, w - 2, h - 2);
        renderer.setScissor(column * w, y, w - 2, h - 2);
        renderer.render(scene, camera);
      }
    }
    hooks.frames++;
    hooks.ready = true;
    requestAnimationFrame(frame);
  };
  requestAnimationFrame(frame);
}

main().catch((error: unknown) => {
  hooks.error = error instanceof Error ? error.message : String(error);
});
