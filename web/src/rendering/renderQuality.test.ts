import { describe, expect, it } from 'vitest';
import { isSoftwareRenderer, qualityFor } from './renderQuality';
import type { RenderQuality } from './renderQuality';

function expectEach(names: string[], software: boolean, quality: Partial<RenderQuality>): void {
  for (const name of names) {
    expect(isSoftwareRenderer(name), name).toBe(software);
    expect(qualityFor(name)).toMatchObject(quality);
  }
}

describe('render quality', () => {
  it('takes the software rasterisers browsers report for software', () => {
    expectEach(
      [
        'ANGLE (Google, Vulkan 1.3.0 (SwiftShader Device (Subzero) (0x0000C0DE)), SwiftShader driver)',
        'Google SwiftShader',
        'llvmpipe (LLVM 15.0.6, 256 bits)',
        'Mesa/X.org, softpipe',
        'ANGLE (Microsoft, Microsoft Basic Render Driver Direct3D11 vs_5_0 ps_5_0)',
        'Apple Software Renderer',
      ],
      true,
      { antialias: false, maxPixelRatio: 1, shading: 'lambert' },
    );
  });

  it('keeps multisampling and a dense canvas on GPUs and when nothing is reported', () => {
    expectEach(
      [
        'ANGLE (NVIDIA, NVIDIA GeForce RTX 3060 Direct3D11 vs_5_0 ps_5_0, D3D11)',
        'Apple M1',
        'Mali-G78',
        'Mesa Intel(R) UHD Graphics 620 (KBL GT2)',
        'WebKit WebGL',
        '',
      ],
      false,
      { antialias: true, maxPixelRatio: 2, shading: 'standard' },
    );
  });
});
