/// <reference types="vitest/config" />
import { defineConfig } from 'vite';

// The build is served by Flask: index.html at /, bundles under /assets/.
export default defineConfig({
  base: '/',
  build: {
    outDir: '../shapebreeder/static',
    emptyOutDir: true,
    // No data: URLs, so a strict CSP needs no exceptions.
    assetsInlineLimit: 0,
    // three.js alone is ~700 kB minified: one chunk, shared by the two pages.
    chunkSizeWarningLimit: 1000,
    rolldownOptions: {
      // bench.html is bench/render.py's plain three.js baseline, on the same three
      // (paths relative to web/, where `npm run build` runs).
      input: {
        index: 'index.html',
        bench: 'bench.html',
      },
    },
  },
  server: {
    // `npm run dev` against a server started with `shapebreeder serve --dev --port 8765`.
    proxy: { '/api': 'http://127.0.0.1:8765' },
  },
  test: {
    include: ['src/**/*.test.ts', 'test/**/*.test.ts'],
    environment: 'node',
  },
});
