/**
 * The Chromium rows of `npm run bench`: the app built with the repo's vite.config.ts into a temp folder and served
 * by `vite preview` (COOP/COEP, so WASM threads work; a build, because a dev server may reload the page when it
 * discovers a dependency mid-run), which also serves the checkpoint file by URL with Range support; headless
 * /usr/bin/chromium through playwright-core; the app's benchmark page (web/bench.html) driven through
 * `window.reloc3rBench.run`.
 * Each configuration runs in a fresh page worker; memory is the peak PSS of the Chromium process tree, sampled
 * from /proc while it runs.
 */
import { createReadStream, mkdtempSync, rmSync, statSync } from 'node:fs';
import type { IncomingMessage, ServerResponse } from 'node:http';
import { tmpdir } from 'node:os';
import { join } from 'node:path';
import { chromium, type Page } from 'playwright-core';
import { build, preview, type Plugin } from 'vite';
import type { BackendBenchRun } from '../../src/model/bench-stages.ts';
import type { Reloc3rConfig } from '../../src/model/config.ts';
import type { BenchConfig } from '../../web/bench/protocol.ts';
import type { BenchEnvironment, BenchPageReport, BenchPlan } from '../../web/bench/runner.ts';
import { sampleTreeMemory } from './machine.ts';

export const CHROMIUM_EXECUTABLE = '/usr/bin/chromium';
const CHROMIUM_ARGS = [
  '--no-sandbox', '--disable-background-networking', '--disable-component-update', '--disable-sync',
  '--no-first-run', '--disable-quic', '--disable-dev-shm-usage', '--enable-unsafe-webgpu',
];
const WEIGHTS_PATH = '/__bench/weights/model.safetensors';

/** Serves one file at WEIGHTS_PATH, honouring single byte ranges (the page reads the header with Range requests). */
function serveWeights(file: string): Plugin {
  return {
    name: 'reloc3r-bench-weights',
    configurePreviewServer(server) {
      server.middlewares.use((req: IncomingMessage, res: ServerResponse, next: () => void) => {
        if (req.url?.split('?')[0] !== WEIGHTS_PATH) return next();
        const size = statSync(file).size;
        const m = /^bytes=(\d+)-(\d*)$/.exec(req.headers.range ?? '');
        const start = m ? Number(m[1]) : 0;
        const end = m && m[2] ? Math.min(Number(m[2]), size - 1) : size - 1;
        res.setHeader('Content-Type', 'application/octet-stream');
        res.setHeader('Accept-Ranges', 'bytes');
        res.setHeader('Cross-Origin-Resource-Policy', 'same-origin');
        res.setHeader('Content-Length', String(end - start + 1));
        if (m) {
          res.statusCode = 206;
          res.setHeader('Content-Range', `bytes ${start}-${end}/${size}`);
        }
        if (req.method === 'HEAD') return void res.end();
        createReadStream(file, { start, end }).pipe(res);
      });
    },
  };
}

export interface ChromiumBenchOptions {
  repoRoot: string;
  checkpoint: string;
  /** Architecture to pass to the page (default: the official one). */
  config?: Reloc3rConfig;
  modelLabel: string;
  modes: (224 | 512)[];
  runs: number;
  warmup: number;
  /** One WASM configuration per thread count. */
  threads: number[];
  log: (line: string) => void;
}

export interface ChromiumBenchResult {
  chromium: string;
  environment: BenchEnvironment;
  /** Summed PSS of the Chromium processes with the page open and idle (before any model). */
  idleTreeMb: number;
  runs: BackendBenchRun[];
}

async function runOne(page: Page, plan: BenchPlan): Promise<BenchPageReport> {
  return page.evaluate(async (p) => {
    const api = window.reloc3rBench;
    if (!api) throw new Error('the benchmark page did not start (window.reloc3rBench is missing)');
    return api.run(p);
  }, plan);
}

export async function runChromiumBench(options: ChromiumBenchOptions): Promise<ChromiumBenchResult> {
  const configFile = join(options.repoRoot, 'vite.config.ts');
  const outDir = mkdtempSync(join(tmpdir(), 'reloc3r-bench-dist-'));
  await build({ configFile, logLevel: 'error', build: { outDir, emptyOutDir: true } });
  const server = await preview({
    configFile,
    logLevel: 'error',
    build: { outDir },
    preview: { host: '127.0.0.1', port: 0, strictPort: false },
    plugins: [serveWeights(options.checkpoint)],
  });
  const base = server.resolvedUrls?.local[0];
  if (!base) throw new Error('vite preview gave no URL');
  const browser = await chromium.launch({ executablePath: CHROMIUM_EXECUTABLE, headless: true, args: CHROMIUM_ARGS });
  const isChromium = (cmd: string): boolean => cmd.includes('chromium') || cmd.includes('chrome');
  try {
    const page = await browser.newPage();
    page.on('console', (m) => {
      const text = m.text();
      if (text.startsWith('[bench]')) options.log(`  chromium: ${text.slice(8)}`);
      else if (m.type() === 'error') options.log(`  chromium console error: ${text}`);
    });
    page.on('pageerror', (e) => options.log(`  chromium page error: ${e.message}`));
    await page.goto(`${base}bench.html?weights=${encodeURIComponent(WEIGHTS_PATH)}`);
    await page.waitForSelector('#bench[data-ready="true"]', { timeout: 120_000 });
    const environment = await page.evaluate(() => window.reloc3rBench!.environment);
    if (!environment.crossOriginIsolated) throw new Error('the benchmark page is not cross-origin isolated: WASM threads would be off');
    const idle = sampleTreeMemory(process.pid, { include: isChromium }).stop();
    const runs: BackendBenchRun[] = [];
    for (const threads of options.threads) {
      const config: BenchConfig = { id: `chromium-wasm-${threads}t`, label: `Chromium WASM, ${threads} thread${threads > 1 ? 's' : ''}`, backend: 'wasm', computeType: 'float32', threads };
      const plan: BenchPlan = {
        model: { kind: 'url', url: WEIGHTS_PATH, configUrl: null, config: options.config, label: options.modelLabel },
        configs: [config],
        modes: options.modes,
        runs: options.runs,
        warmup: options.warmup,
      };
      options.log(`chromium: ${config.label}`);
      const sampler = sampleTreeMemory(process.pid, { include: isChromium });
      let mem: ReturnType<typeof sampler.stop>;
      let report: BenchPageReport;
      try {
        report = await runOne(page, plan);
      } finally {
        mem = sampler.stop();
      }
      const run = report.runs[0];
      runs.push({
        ...run,
        id: config.id,
        peakMemoryMb: mem.totalPeakMb,
        memoryNote:
          `Chromium process tree peak PSS (idle page ${idle.totalPeakMb} MiB; largest process: ${mem.largestType} ${mem.largestPeakMb} MiB)` +
          (run.peakMemoryMb !== null ? `; page JS+WASM snapshot ${run.peakMemoryMb} MiB` : ''),
      });
    }
    return { chromium: browser.version(), environment, idleTreeMb: idle.totalPeakMb, runs };
  } finally {
    await browser.close();
    await server.close();
    rmSync(outDir, { recursive: true, force: true });
  }
}
