/**
 * The app under its Content-Security-Policy: the built pages carry the CSP as <meta> (no 'unsafe-eval', no
 * 'unsafe-inline'), `vite preview` and `vite` send it as a header with frame-ancestors, nosniff and
 * Referrer-Policy; a pair run and a video run complete with zero `securitypolicyviolation` events (page and
 * workers) and no CSP console error; an injected inline script is blocked and reported by both policies.
 */
import { readFile } from 'node:fs/promises';
import { join } from 'node:path';
import { createServer } from 'vite';
import { afterAll, beforeAll, describe, expect, it } from 'vitest';
import { dataDir, repoRoot } from '../support/paths.ts';
import { buildAndServe, launch, type BuiltApp, type Session } from './support/app-harness.ts';
import { goldenImages, openGoldenCheckpoint } from './support/fixtures.ts';

const APPLE = join(dataDir, 'video_cotracker_apple', 'apple.mp4');

interface Violation {
  directive: string;
  blocked: string;
  where: string;
  /** Script position that caused it (for the failure message). */
  source?: string;
}

declare global {
  interface Window {
    __cspViolations?: Violation[];
    __injectedRan?: boolean;
  }
}

let app: BuiltApp;
let session: Session;
const workerViolations: Violation[] = [];

const page = () => session.page;
const pageViolations = async (): Promise<Violation[]> => page().evaluate(() => window.__cspViolations ?? []);

beforeAll(async () => {
  app = await buildAndServe();
  session = await launch();
  await session.context.addInitScript(() => {
    window.__cspViolations = [];
    document.addEventListener('securitypolicyviolation', (e) =>
      window.__cspViolations?.push({
        directive: e.effectiveDirective,
        blocked: e.blockedURI,
        where: 'page',
        source: `${e.sourceFile}:${e.lineNumber}:${e.columnNumber} ${e.sample}`,
      }),
    );
  });
  // Workers report violations on their own global scope; listen there as soon as each one exists.
  page().on('worker', (worker) => {
    void worker
      .evaluate(() => {
        const scope = self as unknown as { __v?: Violation[] } & typeof globalThis;
        scope.__v = [];
        self.addEventListener('securitypolicyviolation', (e) =>
          scope.__v?.push({ directive: e.effectiveDirective, blocked: e.blockedURI, where: 'worker' }),
        );
      })
      .catch(() => undefined);
    worker.on('close', () => undefined);
  });
  await page().goto(app.url);
  await page().waitForSelector('#app[data-ready="true"]');
}, 300_000);

afterAll(async () => {
  await session?.close();
  await app?.close();
});

async function collectWorkerViolations(): Promise<Violation[]> {
  for (const w of page().workers()) {
    const v = await w.evaluate(() => (self as unknown as { __v?: Violation[] }).__v ?? []).catch(() => []);
    workerViolations.push(...v);
  }
  return workerViolations;
}

describe('Content-Security-Policy', () => {
  it('is in the built pages as <meta> and in the preview and dev headers', async () => {
    for (const page of ['index.html', 'bench.html']) {
      const html = await readFile(join(app.outDir, page), 'utf8');
      const meta = /<meta http-equiv="Content-Security-Policy" content="([^"]+)"/.exec(html)?.[1] ?? '';
      expect(meta).toContain("script-src 'self' 'wasm-unsafe-eval'");
      expect(meta).toContain("object-src 'none'");
      expect(meta).toContain("base-uri 'none'");
      expect(meta).not.toContain('unsafe-eval;');
      expect(meta).not.toMatch(/'unsafe-eval'|'unsafe-inline'/);
      expect(html.indexOf('Content-Security-Policy')).toBeLessThan(html.indexOf('<script'));
    }
    const res = await fetch(app.url);
    expect(res.headers.get('content-security-policy')).toContain("frame-ancestors 'none'");
    expect(res.headers.get('x-content-type-options')).toBe('nosniff');
    expect(res.headers.get('referrer-policy')).toBe('no-referrer');

    const dev = await createServer({
      configFile: join(repoRoot, 'vite.config.ts'),
      logLevel: 'error',
      server: { port: 0, strictPort: false },
    });
    await dev.listen();
    try {
      const devRes = await fetch(dev.resolvedUrls!.local[0]);
      expect(devRes.headers.get('content-security-policy')).toContain(
        "connect-src 'self' blob: data: https://huggingface.co",
      );
      expect(devRes.headers.get('content-security-policy')).toContain("frame-ancestors 'none'");
      expect(devRes.headers.get('x-content-type-options')).toBe('nosniff');
      expect(devRes.headers.get('referrer-policy')).toBe('no-referrer');
    } finally {
      await dev.close();
    }
  });

  it('runs a pair with zero violations', async () => {
    const p = page();
    await openGoldenCheckpoint(p);
    await p.getByLabel('Image 1', { exact: true }).setInputFiles(goldenImages.view1);
    await p.getByLabel('Image 2', { exact: true }).setInputFiles(goldenImages.view2);
    await expect.poll(() => p.getByTestId('image-slot-2').textContent()).toContain('view2.png');
    await p.getByRole('radio', { name: '224', exact: true }).check();
    await p.getByRole('button', { name: /^Run( again)?$/ }).click();
    await p.waitForFunction(
      () => Number(document.querySelector('[data-testid=scene]')?.getAttribute('data-pairs') ?? '0') > 0,
      null,
      { timeout: 90_000 },
    );
    expect(await pageViolations()).toEqual([]);
    expect(await collectWorkerViolations()).toEqual([]);
  }, 200_000);

  it('runs a video with zero violations', async () => {
    const p = page();
    await p.getByRole('tab', { name: /Video \/ image set/ }).click();
    await p.waitForFunction(() => document.querySelector('#app')?.getAttribute('data-mode') === 'video');
    const ready = await p.getByTestId('model-status').textContent();
    if (!ready?.includes('ready')) {
      await openGoldenCheckpoint(p);
    }
    await p.getByRole('radio', { name: '224', exact: true }).check();
    await p.getByLabel('Video or images', { exact: true }).setInputFiles(APPLE);
    await expect.poll(() => p.getByTestId('frame-strip').locator('button').count(), { timeout: 60_000 }).toBe(25);
    await p.getByRole('button', { name: 'Localize frames' }).click();
    await p.waitForFunction(
      () => Number(document.querySelector('[data-testid=trajectory-scene]')?.getAttribute('data-frames') ?? '0') >= 25,
      null,
      { timeout: 180_000 },
    );
    expect(await pageViolations()).toEqual([]);
    expect(await collectWorkerViolations()).toEqual([]);
    expect(session.consoleErrors.filter((m) => /Content Security Policy/i.test(m))).toEqual([]);
  }, 300_000);

  it('blocks an injected inline script and reports it', async () => {
    const p = page();
    await p.evaluate(() => {
      const s = document.createElement('script');
      s.textContent = 'window.__injectedRan = true;';
      document.head.append(s);
    });
    // Reported once per policy in force: the <meta> and the preview server's header both block it.
    await expect.poll(async () => (await pageViolations()).length).toBe(2);
    const seen = await pageViolations();
    console.info(`[csp] injected inline script: ${JSON.stringify(seen)}`);
    expect(seen.every((v) => v.directive === 'script-src-elem' && v.blocked === 'inline')).toBe(true);
    expect(await p.evaluate(() => window.__injectedRan === true)).toBe(false);
  });
});
