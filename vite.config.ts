import { resolve } from 'node:path';
import { defineConfig, type Plugin } from 'vite';
import { contentSecurityPolicy, hardeningHeaders } from './csp.config.ts';

// Cross-origin isolation gives SharedArrayBuffer, which multi-threaded WASM needs.
export const isolationHeaders = {
  'Cross-Origin-Opener-Policy': 'same-origin',
  'Cross-Origin-Embedder-Policy': 'require-corp',
};

/** The CSP right after <meta charset> in every built page's <head>, before any script (csp.config.ts). */
function cspMeta(): Plugin {
  return {
    name: 'reloc3r-csp-meta',
    apply: 'build',
    transformIndexHtml: {
      order: 'post',
      handler(html) {
        const meta = `<meta http-equiv="Content-Security-Policy" content="${contentSecurityPolicy()}" />`;
        const charset = /<meta charset="utf-8" \/>/i;
        if (!charset.test(html)) throw new Error('reloc3r-csp-meta: a page without <meta charset="utf-8" />');
        return html.replace(charset, (m) => `${m}\n    ${meta}`);
      },
    },
  };
}

export default defineConfig({
  root: 'web',
  // Relative asset URLs: the built app works from any sub-path of a static host.
  base: './',
  publicDir: '../public',
  plugins: [cspMeta()],
  server: { host: '127.0.0.1', port: 5173, headers: { ...isolationHeaders, ...hardeningHeaders(true) } },
  preview: { host: '127.0.0.1', port: 4173, headers: { ...isolationHeaders, ...hardeningHeaders(false) } },
  optimizeDeps: { exclude: ['onnxruntime-web'], include: ['onnx-proto'] }, // CJS dep of src/model/graph: pre-bundle up front
  worker: { format: 'es' },
  build: {
    outDir: '../dist',
    emptyOutDir: true,
    target: 'es2022',
    rolldownOptions: {
      // Two pages: the app and the benchmark page (web/bench.html, issue 7).
      input: {
        index: resolve(import.meta.dirname, 'web/index.html'),
        bench: resolve(import.meta.dirname, 'web/bench.html'),
      },
      // ORT's pthread workers import their own chunk; it must not contain page code (toolchain.md §5.1).
      // The CPU-only build (onnxruntime-web/wasm) gets a chunk of its own, so its pthread workers load only it.
      output: {
        codeSplitting: {
          groups: [
            { name: 'ort-cpu', test: /node_modules[\\/]onnxruntime-web[\\/]dist[\\/]ort\.wasm\./, priority: 2 },
            { name: 'ort', test: /node_modules[\\/]onnxruntime-(web|common)/, priority: 1 },
          ],
        },
      },
    },
  },
});
