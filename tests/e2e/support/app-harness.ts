/**
 * e2e harness: build the app once with Vite's JS API into a temp folder, serve it with `preview()` on 127.0.0.1,
 * and drive system Chromium through playwright-core with a fresh profile (toolchain.md §5). Records every
 * request the page and its workers make, every console error and page error.
 */
import { mkdtempSync, rmSync } from 'node:fs';
import { tmpdir } from 'node:os';
import { join } from 'node:path';
import { chromium, type BrowserContext, type Page, type Request } from 'playwright-core';
import { build, preview, type PreviewServer } from 'vite';
import { CHROMIUM_ARGS, CHROMIUM_EXECUTABLE } from '../../../scripts/headless-chromium.ts';
import { repoRoot } from '../../support/paths.ts';

const configFile = join(repoRoot, 'vite.config.ts');

export interface BuiltApp {
  outDir: string;
  url: string;
  close(): Promise<void>;
}

/** Builds the app into a fresh temp folder and serves it; `close()` stops the server and deletes the folder. */
export async function buildAndServe(): Promise<BuiltApp> {
  const outDir = mkdtempSync(join(tmpdir(), 'reloc3r-e2e-dist-'));
  await build({ configFile, logLevel: 'error', build: { outDir, emptyOutDir: true } });
  const server: PreviewServer = await preview({
    configFile,
    logLevel: 'error',
    build: { outDir },
    preview: { host: '127.0.0.1', port: 0, strictPort: false },
  });
  const url = server.resolvedUrls?.local[0];
  if (!url) throw new Error('vite preview gave no URL');
  return {
    outDir,
    url,
    async close() {
      await server.close();
      rmSync(outDir, { recursive: true, force: true });
    },
  };
}

export interface Session {
  context: BrowserContext;
  page: Page;
  /** Every request URL made by the page and its workers, in order. */
  requests: string[];
  consoleErrors: string[];
  close(): Promise<void>;
}

/**
 * Settings every e2e profile starts with (unless a test passes its own): fp32, because the app's results are
 * compared with the CLI's fp32 and the default precision on WASM is decided by measurement (it may be int8 on
 * another machine); 1 WASM thread, so no background thread calibration competes with the test for the cores.
 */
export const E2E_SETTINGS: Readonly<Record<string, unknown>> = Object.freeze({ dtype: 'fp32', wasmThreads: 1 });

/**
 * Launches Chromium with a fresh profile (persists across page reloads within this session). `settings` seed the
 * app's stored settings before its first load (null: the app's own defaults).
 */
export async function launch(
  options: { viewport?: { width: number; height: number }; settings?: Readonly<Record<string, unknown>> | null } = {},
): Promise<Session> {
  const userDataDir = mkdtempSync(join(tmpdir(), 'reloc3r-e2e-profile-'));
  const context = await chromium.launchPersistentContext(userDataDir, {
    executablePath: CHROMIUM_EXECUTABLE,
    headless: true,
    viewport: options.viewport ?? { width: 1360, height: 900 },
    args: CHROMIUM_ARGS,
    acceptDownloads: true,
  });
  const requests: string[] = [];
  const consoleErrors: string[] = [];
  const onRequest = (r: Request) => requests.push(r.url());
  context.on('request', onRequest);
  const settings = options.settings === undefined ? E2E_SETTINGS : options.settings;
  if (settings)
    await context.addInitScript((seed) => {
      // Only into a profile that has none yet: what the app saves later survives reloads.
      try {
        if (!localStorage.getItem('reloc3r.settings.v1')) localStorage.setItem('reloc3r.settings.v1', seed);
      } catch {
        /* about:blank and the like have no storage */
      }
    }, JSON.stringify(settings));
  const page = context.pages()[0] ?? (await context.newPage());
  page.on('console', (m) => {
    if (m.type() === 'error') consoleErrors.push(m.text());
  });
  page.on('pageerror', (e) => consoleErrors.push(`pageerror: ${e.message}`));
  return {
    context,
    page,
    requests,
    consoleErrors,
    async close() {
      await context.close();
      rmSync(userDataDir, { recursive: true, force: true });
    },
  };
}

/** Requests that left 127.0.0.1 (blob: and data: URLs never leave the page). */
export function foreignRequests(urls: readonly string[]): string[] {
  return urls.filter((u) => {
    if (u.startsWith('blob:') || u.startsWith('data:')) return false;
    try {
      return new URL(u).hostname !== '127.0.0.1';
    } catch {
      return true;
    }
  });
}
