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
import { chromium, type BrowserContext, type Page } from 'playwright-core';
import { build, preview, type Plugin } from 'vite';
import type { BenchConfig, BenchStartTrace } from '../../web/bench/protocol.ts';
import type { BenchEnvironment } from '../../web/bench/runner.ts';
import { CHROMIUM_ARGS, CHROMIUM_EXECUTABLE } from '../headless-chromium.ts';
import { sampleTreeMemory } from './machine.ts';
import { sendFileRange } from './send-file-range.ts';
import type { SteppedBackend } from './stepped.ts';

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
  /** Called with the browser's process id just before the sessions are created (e.g. to start a memory probe). */
  onBrowser?: (rootPid: number) => void;
  /**
   * The profile folder of an 'opfs' run, reused across launches so the copy is made once (one browser at a time
   * per folder). Unset: a fresh temp profile, removed when that browser closes.
   */
  opfsProfile?: string;
  /**
   * 'url' (default): the file `weights` read by Range requests; 'opfs': read as the app reads its weights cache,
   * from an OPFS File (the page copies the file into OPFS once, in a persistent profile, so the quota allows it);
   * 'page-blob': random full-size fp32 weights made in the page as a Blob (not timed), read by Blob slices.
   */
  weightsFrom?: 'url' | 'opfs' | 'page-blob';
}

export type ChromiumBackend = SteppedBackend & {
  environment: BenchEnvironment;
  browserVersion: string;
  /** Where session creation's time went (configurations with `trace`). */
  startTrace: BenchStartTrace | null;
};

export interface ChromiumHost {
  open(o: ChromiumBackendOptions): Promise<ChromiumBackend>;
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
  /** Open browsers, each with what closes it (and removes its fresh profile). */
  const browsers = new Map<BrowserContext, () => Promise<void>>();

  async function open(o: ChromiumBackendOptions): Promise<ChromiumBackend> {
    const before = chromiumChildren();
    const launchOptions = { executablePath: CHROMIUM_EXECUTABLE, headless: true, args: CHROMIUM_ARGS };
    const freshProfile =
      o.weightsFrom === 'opfs' && !o.opfsProfile ? mkdtempSync(join(tmpdir(), 'reloc3r-bench-profile-')) : null;
    const profile = o.weightsFrom === 'opfs' ? (o.opfsProfile ?? freshProfile) : null;
    const browser = profile
      ? await chromium.launchPersistentContext(profile, launchOptions)
      : await (await chromium.launch(launchOptions)).newContext();
    const root = [...chromiumChildren()].find((pid) => !before.has(pid));
    const closeBrowser = async (): Promise<void> => {
      browsers.delete(browser);
      const launched = browser.browser();
      await browser.close();
      if (freshProfile) rmSync(freshProfile, { recursive: true, force: true });
      await launched?.close();
    };
    try {
      const page: Page = browser.pages()[0] ?? (await browser.newPage());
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
      const sampler = root ? sampleTreeMemory(root) : null;
      const url = `${WEIGHTS_PREFIX}${o.weights}`;
      if (root) o.onBrowser?.(root);
      const opened = await page.evaluate(
        ([config, url, label, from]) =>
          window.reloc3rBench!.open(
            from === 'page-blob'
              ? { kind: 'random-full' }
              : from === 'opfs'
                ? { kind: 'opfs-copy', url, label }
                : { kind: 'url', url, configUrl: null, label },
            config,
          ),
        [o.config, url, o.modelLabel, o.weightsFrom ?? 'url'] as const,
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
        browserVersion: browser.browser()?.version() ?? 'unknown',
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
      await closeBrowser();
      throw e;
    }
  }

  return {
    open,
    async close() {
      for (const close of [...browsers.values()]) await close();
      await server.close();
      rmSync(outDir, { recursive: true, force: true });
    },
  };
}
