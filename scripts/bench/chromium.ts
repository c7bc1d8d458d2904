/**
 * The Chromium rows of `npm run bench`: the app built with the repo's vite.config.ts into a temp folder and served
 * by `vite preview` (COOP/COEP, so WASM threads work; a build, because a dev server may reload the page when it
 * discovers a dependency mid-run), which also serves the checkpoint files by URL with Range support. Each backend
 * configuration gets its own headless /usr/bin/chromium (playwright-core), so its memory is its own process tree:
 * the app's benchmark page (web/bench.html) creates the sessions in a worker (`window.reloc3rBench.open`), then
 * runs one pair per `pair` call, so the driver can alternate it with onnxruntime-node round by round.
 */
import { mkdtempSync, readdirSync, readFileSync, rmSync } from 'node:fs';
import type { IncomingMessage, ServerResponse } from 'node:http';
import { tmpdir } from 'node:os';
import { join } from 'node:path';
import { chromium, type Browser, type BrowserContext, type Page } from 'playwright-core';
import { build, preview, type Plugin } from 'vite';
import type { BenchConfig, BenchStartTrace } from '../../web/bench/protocol.ts';
import type { BenchEnvironment } from '../../web/bench/runner.ts';
import { CHROMIUM_ARGS, CHROMIUM_EXECUTABLE } from '../headless-chromium.ts';
import { sampleTreeMemory } from './machine.ts';
import { sendFileRange } from './send-file-range.ts';
import type { SteppedBackend } from './stepped.ts';
import type { ThreadTiming } from '../../src/worker/thread-choice.ts';

const WEIGHTS_PREFIX = '/__bench/weights/';

/** Serves `files` (name -> path) under WEIGHTS_PREFIX, honouring single byte ranges (the page reads headers with Range). */
function serveWeights(files: ReadonlyMap<string, string>): Plugin {
  return {
    name: 'reloc3r-bench-weights',
    configurePreviewServer(server) {
      server.middlewares.use((req: IncomingMessage, res: ServerResponse, next: () => void) => {
        const path = req.url?.split('?')[0] ?? '';
        const file = path.startsWith(WEIGHTS_PREFIX) ? files.get(path.slice(WEIGHTS_PREFIX.length)) : undefined;
        if (!file) return next();
        sendFileRange(req, res, file, { 'Cross-Origin-Resource-Policy': 'same-origin' });
      });
    },
  };
}

/** Direct child processes of this one whose command line names Chromium. */
function chromiumChildren(): Set<number> {
  const out = new Set<number>();
  for (const name of readdirSync('/proc')) {
    if (!/^\d+$/.test(name)) continue;
    try {
      const stat = readFileSync(`/proc/${name}/stat`, 'utf8');
      const ppid = Number(stat.slice(stat.lastIndexOf(')') + 2).split(' ')[1]);
      if (ppid === process.pid && /chrom/.test(readFileSync(`/proc/${name}/cmdline`, 'utf8'))) out.add(Number(name));
    } catch {
      // gone
    }
  }
  return out;
}

export interface ChromiumBackendOptions {
  config: BenchConfig;
  /** Name of a file given to startChromiumHost. */
  weights: string;
  modelLabel: string;
  /**
   * 'url' (default): the file `weights` read by Range requests; 'opfs': the file copied once into OPFS (not
   * timed; a persistent profile, since a fresh context's quota is too small), read by Blob slices of its OPFS
   * File, as the app's worker reads its cached file.
   */
  weightsFrom?: 'url' | 'opfs';
  /**
   * Profile folder for 'opfs', kept between runs so the copy is made once (one browser at a time per folder).
   * Unset: a fresh temp profile, removed when that browser closes.
   */
  profileDir?: string;
  /** Called with the browser's process id just before the sessions are created (e.g. to start a memory probe). */
  onBrowser?: (rootPid: number) => void;
}

export type ChromiumBackend = SteppedBackend & {
  environment: BenchEnvironment;
  browserVersion: string;
  /** Where session creation's time went (configurations with `trace`). */
  startTrace: BenchStartTrace | null;
};

export interface ChromiumHost {
  open(o: ChromiumBackendOptions): Promise<ChromiumBackend>;
  /** The app's thread calibration on the benchmark page (its own browser, closed after), per thread count. */
  calibrate(threads: readonly number[], runs: number): Promise<ThreadTiming[]>;
  close(): Promise<void>;
}

export async function startChromiumHost(
  repoRoot: string,
  files: ReadonlyMap<string, string>,
  log: (line: string) => void,
): Promise<ChromiumHost> {
  const configFile = join(repoRoot, 'vite.config.ts');
  const outDir = mkdtempSync(join(tmpdir(), 'reloc3r-bench-dist-'));
  await build({ configFile, logLevel: 'error', build: { outDir, emptyOutDir: true } });
  const server = await preview({
    configFile,
    logLevel: 'error',
    build: { outDir },
    preview: { host: '127.0.0.1', port: 0, strictPort: false },
    plugins: [serveWeights(files)],
  });
  const base = server.resolvedUrls?.local[0];
  if (!base) throw new Error('vite preview gave no URL');
  /** What closes each open browser (a launched one, or a persistent context's). */
  const closers = new Set<() => Promise<void>>();

  async function open(o: ChromiumBackendOptions): Promise<ChromiumBackend> {
    const before = chromiumChildren();
    const launch = { executablePath: CHROMIUM_EXECUTABLE, headless: true, args: CHROMIUM_ARGS };
    let page: Page;
    let browserVersion: string;
    let close: () => Promise<void>;
    if (o.weightsFrom === 'opfs') {
      const fresh = o.profileDir ? null : mkdtempSync(join(tmpdir(), 'reloc3r-bench-profile-'));
      const context: BrowserContext = await chromium.launchPersistentContext(o.profileDir ?? fresh!, launch);
      close = async () => {
        await context.close();
        if (fresh) rmSync(fresh, { recursive: true, force: true });
      };
      page = context.pages()[0] ?? (await context.newPage());
      browserVersion = await page.evaluate(() => navigator.userAgent.match(/Chrome\/([\d.]+)/)?.[1] ?? 'unknown');
    } else {
      const browser: Browser = await chromium.launch(launch);
      close = () => browser.close();
      page = await browser.newPage();
      browserVersion = browser.version();
    }
    closers.add(close);
    const root = [...chromiumChildren()].find((pid) => !before.has(pid));
    const closeBrowser = async (): Promise<void> => {
      closers.delete(close);
      await close();
    };
    // Stopped on every way out: a running sampler keeps the driver's process alive.
    let sampler: ReturnType<typeof sampleTreeMemory> | null = null;
    try {
      page.on('console', (m) => {
        const text = m.text();
        if (text.startsWith('[bench]')) log(`  chromium: ${text.slice(8)}`);
        else if (m.type() === 'error') log(`  chromium console error: ${text}`);
      });
      page.on('pageerror', (e) => log(`  chromium page error: ${e.message}`));
      await page.goto(`${base}bench.html`);
      await page.waitForSelector('#bench[data-ready="true"]', { timeout: 120_000 });
      const environment = await page.evaluate(() => window.reloc3rBench!.environment);
      if (!environment.crossOriginIsolated)
        throw new Error('the benchmark page is not cross-origin isolated: WASM threads would be off');
      const idle = root ? sampleTreeMemory(root).stop() : null;
      sampler = root ? sampleTreeMemory(root) : null;
      const url = `${WEIGHTS_PREFIX}${o.weights}`;
      if (root) o.onBrowser?.(root);
      const opened = await page.evaluate(
        ([config, url, label, opfs]) =>
          window.reloc3rBench!.open(
            opfs ? { kind: 'opfs', url, label } : { kind: 'url', url, configUrl: null, label },
            config,
          ),
        [o.config, url, o.modelLabel, o.weightsFrom === 'opfs'] as const,
      );
      return {
        id: o.config.id,
        label: o.config.label,
        runtime: 'onnxruntime-web',
        backend: o.config.backend,
        threads: o.config.threads,
        sessionCreateMs: opened.sessionCreateMs,
        startTrace: opened.startTrace,
        weightDtypes: [],
        environment,
        browserVersion,
        pair: (mode) => page.evaluate(([h, m]) => window.reloc3rBench!.pair(h, m), [opened.handle, mode] as const),
        async finish() {
          const run = await page.evaluate((h) => window.reloc3rBench!.finish(h), opened.handle);
          const mem = sampler?.stop() ?? null;
          await closeBrowser();
          return {
            weightDtypes: run.weightDtypes,
            peakMemoryMb: mem?.totalPeakMb ?? null,
            memoryNote: mem
              ? `Chromium process tree peak PSS (idle page ${idle?.totalPeakMb} MiB; largest process: ${mem.largestType} ${mem.largestPeakMb} MiB)` +
                (run.peakMemoryMb !== null ? `; page JS+WASM snapshot ${run.peakMemoryMb} MiB` : '')
              : 'not measured (browser process not found)',
          };
        },
        kill() {
          sampler?.stop();
          void closeBrowser();
        },
      };
    } catch (e) {
      sampler?.stop();
      await closeBrowser();
      throw e;
    }
  }

  async function calibrate(threads: readonly number[], runs: number): Promise<ThreadTiming[]> {
    const browser = await chromium.launch({ executablePath: CHROMIUM_EXECUTABLE, headless: true, args: CHROMIUM_ARGS });
    try {
      const page = await browser.newPage();
      page.on('console', (m) => {
        if (m.text().startsWith('[bench]')) log(`  chromium: ${m.text().slice(8)}`);
      });
      await page.goto(`${base}bench.html`);
      await page.waitForSelector('#bench[data-ready="true"]', { timeout: 120_000 });
      return await page.evaluate(([t, r]) => window.reloc3rBench!.calibrate(t, r), [threads, runs] as const);
    } finally {
      await browser.close();
    }
  }

  return {
    open,
    calibrate,
    async close() {
      for (const c of [...closers]) await c();
      await server.close();
      rmSync(outDir, { recursive: true, force: true });
    },
  };
}
