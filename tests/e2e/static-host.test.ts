/**
 * The built app on a plain static host: served under a sub-path by a bare node:http file server that sets no
 * special headers. The service worker (public/sw.js) makes the page cross-origin isolated after its one reload,
 * so WASM gets SharedArrayBuffer. The app's own defaults (no e2e settings): the WASM thread calibration runs in
 * the background, each candidate count in its own worker, and ORT honours every count; with 2 threads set in
 * Settings (where the cores allow) a catalog model (local Hugging Face stand-in) is downloaded and runs the golden
 * pair, and the worker reports from ORT itself that 2 threads ran on SharedArrayBuffer memory, which is the count
 * the model card shows. Then, with the browser offline, a reload still gives the app, the stored calibration (not
 * measured again), the model from the weights cache, the same threads and the same result.
 */
import { createServer, type Server } from 'node:http';
import { readFile, stat } from 'node:fs/promises';
import { mkdtempSync, rmSync } from 'node:fs';
import { tmpdir } from 'node:os';
import { extname, join, normalize } from 'node:path';
import { afterAll, beforeAll, describe, expect, it } from 'vitest';
import { build } from 'vite';
import { start, type HfServer } from '../support/hf-server.ts';
import { repoRoot } from '../support/paths.ts';
import { launch, type Session } from './support/app-harness.ts';
import { cliPose, goldenImages, maxAbsDiff, type CliPose } from './support/fixtures.ts';

const SUB = '/apps/reloc3r/';
const TYPES: Record<string, string> = {
  '.html': 'text/html',
  '.js': 'text/javascript',
  '.mjs': 'text/javascript',
  '.css': 'text/css',
  '.wasm': 'application/wasm',
  '.json': 'application/json',
  '.jpg': 'image/jpeg',
  '.png': 'image/png',
  '.md': 'text/markdown',
};

/** A static file server with only Content-Type and Content-Length: no COOP/COEP, nothing else. */
function plainStaticServer(root: string): Promise<{ server: Server; url: string }> {
  const server = createServer((req, res) => {
    void (async () => {
      const path = decodeURIComponent(new URL(req.url ?? '/', 'http://x').pathname);
      if (!path.startsWith(SUB)) {
        res.writeHead(404).end();
        return;
      }
      let file = normalize(join(root, path.slice(SUB.length)));
      if (!file.startsWith(root)) {
        res.writeHead(403).end();
        return;
      }
      if ((await stat(file).catch(() => null))?.isDirectory()) file = join(file, 'index.html');
      const body = await readFile(file).catch(() => null);
      if (!body) {
        res.writeHead(404).end();
        return;
      }
      res.writeHead(200, { 'Content-Type': TYPES[extname(file)] ?? 'application/octet-stream' }).end(body);
    })();
  });
  return new Promise((resolve) =>
    server.listen(0, '127.0.0.1', () => {
      const address = server.address();
      const port = typeof address === 'object' && address ? address.port : 0;
      resolve({ server, url: `http://127.0.0.1:${port}${SUB}` });
    }),
  );
}

let outDir: string;
let host: { server: Server; url: string };
let hf: HfServer;
let session: Session;
let cli: CliPose;
const page = () => session.page;

async function waitReady(): Promise<string> {
  await page().waitForFunction(
    () =>
      (document.querySelector('.progress-box') as HTMLElement | null)?.hidden &&
      document.querySelector('[data-testid=model-status]')?.textContent?.includes(' ready on '),
    undefined,
    { timeout: 180_000 },
  );
  return (await page().getByTestId('model-status').textContent()) ?? '';
}

/** The model card's thread count and what the worker reported from ORT (data attributes of the card). */
async function threadsThatRan(): Promise<{ shown: number; ort: number; sharedArrayBuffer: string }> {
  const status = page().getByTestId('model-status');
  const shown = /ready on WASM · (\d+) threads? \(/.exec((await status.textContent()) ?? '');
  return {
    shown: shown ? Number(shown[1]) : NaN,
    ort: Number(await status.getAttribute('data-ort-threads')),
    sharedArrayBuffer: (await status.getAttribute('data-shared-array-buffer')) ?? '',
  };
}

async function runGoldenPair(): Promise<{ T_1from2: number[][]; T_2from1: number[][] }> {
  const p = page();
  await p.getByLabel('Image 1', { exact: true }).setInputFiles(goldenImages.view1);
  await p.getByLabel('Image 2', { exact: true }).setInputFiles(goldenImages.view2);
  await expect.poll(() => p.getByTestId('image-slot-2').textContent(), { timeout: 30_000 }).toContain('view2.png');
  const before = Number((await p.getByTestId('scene').getAttribute('data-pairs')) ?? '0');
  await p.getByRole('button', { name: 'Run', exact: true }).click();
  await p.waitForFunction(
    (n) => Number(document.querySelector('[data-testid=scene]')?.getAttribute('data-pairs') ?? '0') > n,
    before,
    { timeout: 180_000 },
  );
  return JSON.parse((await p.getByTestId('numbers').getAttribute('data-result')) ?? 'null') as {
    T_1from2: number[][];
    T_2from1: number[][];
  };
}

beforeAll(async () => {
  outDir = mkdtempSync(join(tmpdir(), 'reloc3r-e2e-static-'));
  await build({
    configFile: join(repoRoot, 'vite.config.ts'),
    logLevel: 'error',
    build: { outDir, emptyOutDir: true },
  });
  [host, hf, cli] = await Promise.all([plainStaticServer(outDir), start(), cliPose(224)]);
  session = await launch({ settings: null });
}, 600_000);

afterAll(async () => {
  await session?.close();
  await hf?.close();
  await new Promise((r) => host?.server.close(r));
  rmSync(outDir, { recursive: true, force: true });
});

describe('built app on a plain static host under a sub-path', () => {
  it('becomes cross-origin isolated through its service worker and runs a pair with the chosen threads', async () => {
    const p = page();
    const logs: string[] = [];
    p.on('console', (m) => logs.push(`${m.type()}: ${m.text()}`));
    await p.goto(host.url);
    await p
      .waitForFunction(
        () => window.crossOriginIsolated && document.querySelector('#app[data-ready="true"]'),
        undefined,
        { timeout: 40_000 },
      )
      .catch(async (e: unknown) => {
        const state = await p.evaluate(() => ({
          isolated: window.crossOriginIsolated,
          controlled: navigator.serviceWorker?.controller !== null,
          ready: document.querySelector('#app[data-ready="true"]') !== null,
          href: location.href,
          flag: sessionStorage.getItem('reloc3r.sw-reload'),
          secure: window.isSecureContext,
          hasSw: 'serviceWorker' in navigator,
        }));
        throw new Error(`${String(e)}; page: ${JSON.stringify(state)}; console: ${logs.join(' | ')}`);
      });
    const caps = await p.evaluate(() => ({
      isolated: window.crossOriginIsolated,
      sab: typeof SharedArrayBuffer === 'function',
      cores: navigator.hardwareConcurrency,
      controlled: navigator.serviceWorker.controller !== null,
    }));
    expect(caps).toMatchObject({ isolated: true, sab: true, controlled: true });
    await p.getByText('Settings', { exact: true }).click();
    await expect
      .poll(() => p.getByTestId('capabilities').textContent())
      .toContain(
        `WASM: ${caps.cores} logical core${caps.cores === 1 ? '' : 's'}, cross-origin isolated (threads possible).`,
      );
    // The calibration: 1, 2, 4, ... up to the cores, each timed in a throwaway worker of its own.
    const calibration = p.getByTestId('calibration');
    await expect.poll(() => calibration.textContent(), { timeout: 120_000 }).toContain('Measured on this device');
    const stored = JSON.parse(
      (await p.evaluate(() => localStorage.getItem('reloc3r.thread-calibration.v1'))) ?? 'null',
    ) as { timings: { threads: number; ortThreads: number; fp32Ms: number; q8Ms: number }[]; costMs: number };
    const candidates = caps.cores >= 2 ? [1, 2] : [1];
    expect(stored.timings.slice(0, candidates.length).map((t) => [t.threads, t.ortThreads])).toEqual(
      candidates.map((n) => [n, n]),
    );
    for (const t of stored.timings) expect(t.fp32Ms > 0 && t.q8Ms > 0).toBe(true);
    expect(await calibration.textContent()).toContain(`The calibration took ${(stored.costMs / 1000).toFixed(1)} s`);
    console.log(`thread calibration: ${JSON.stringify(stored)}`);
    if (caps.cores >= 2) await p.getByLabel('WASM threads').selectOption('2');
    const url = p.getByLabel('Model server URL');
    await url.fill(hf.baseUrl);
    await url.press('Enter');
    await p.getByLabel('Backend').selectOption('wasm');
    await p.getByRole('radio', { name: /^Reloc3r-224/ }).check();
    await p.getByRole('button', { name: /^Download Reloc3r-224/ }).click();
    expect(await waitReady()).toContain('Reloc3r-224 ready on WASM');
    const ran = await threadsThatRan();
    const expected = caps.cores >= 2 ? 2 : 1;
    expect(ran).toEqual({ shown: expected, ort: expected, sharedArrayBuffer: 'true' });
    const r = await runGoldenPair();
    expect(maxAbsDiff(r.T_1from2, cli.T_1from2)).toBeLessThanOrEqual(5e-3);
  }, 600_000);

  it('reloads and runs offline: the shell from the service worker, the model from the weights cache', async () => {
    const p = page();
    await session.context.setOffline(true);
    try {
      await p.reload();
      await p.waitForSelector('#app[data-ready="true"]', { timeout: 120_000 });
      expect(await p.evaluate(() => window.crossOriginIsolated)).toBe(true);
      const status = await waitReady();
      expect(status).toContain('Reloc3r-224 ready on WASM');
      expect(status).toContain('from the cache');
      expect(await p.getByTestId('calibration').textContent()).toContain('Measured on this device');
      const expected = (await p.evaluate(() => navigator.hardwareConcurrency)) >= 2 ? 2 : 1;
      expect(await threadsThatRan()).toEqual({ shown: expected, ort: expected, sharedArrayBuffer: 'true' });
      const r = await runGoldenPair();
      expect(maxAbsDiff(r.T_1from2, cli.T_1from2)).toBeLessThanOrEqual(5e-3);
      expect(maxAbsDiff(r.T_2from1, cli.T_2from1)).toBeLessThanOrEqual(5e-3);
    } finally {
      await session.context.setOffline(false);
    }
  }, 600_000);
});
