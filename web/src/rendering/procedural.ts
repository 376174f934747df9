// Models built in the page from three's own geometries (MIT, nothing shipped), welded
// and normalised like a loaded file (see /work/shared/models/SOURCES.md): their UV
// seams and the teapot's patch edges would otherwise open under a displacement.
import { SphereGeometry, TorusKnotGeometry } from 'three';
import type { BufferGeometry } from 'three';
import { preparedGeometry } from './loaders';

export interface ProceduralModel {
  id: string;
  name: string;
  build(): Promise<BufferGeometry>;
}

export const PROCEDURAL_MODELS: readonly ProceduralModel[] = [
  {
    id: 'teapot',
    name: 'Utah teapot',
    async build() {
      const { TeapotGeometry } = await import('three/addons/geometries/TeapotGeometry.js');
      return new TeapotGeometry(0.8, 16);
    },
  },
  { id: 'torus-knot', name: 'Torus knot', build: async () => new TorusKnotGeometry(0.6, 0.2, 256, 32) },
  { id: 'sphere', name: 'Sphere', build: async () => new SphereGeometry(1, 128, 64) },
];

/** The procedural model `id`, welded and normalised; throws for an unknown id. */
export async function proceduralGeometry(id: string): Promise<BufferGeometry> {
  const model = PROCEDURAL_MODELS.find((m) => m.id === id);
  if (model === undefined) throw new Error(`No procedural model “${id}”`);
  const raw = await model.build();
  const geometry = preparedGeometry(raw);
  raw.dispose();
  return geometry;
}
