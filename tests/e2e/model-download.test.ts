/**
 * The built app downloading the model through a local Hugging Face stand-in (tests/support/hf-server.ts serves the
 * golden small checkpoint as siyan824/reloc3r-224 and -512), with the model server setting pointed at it:
 * progress (bytes, %, speed, ETA) while a throttled download runs, resume with a Range request after the
 * connection is cut, the golden pair equal to the CLI, a reload that loads from the cache with no request at all,
 * "Remove" that empties the cache (the next load downloads again), and clear messages for a 404 and for a file
 * that is not a checkpoint while the loaded model keeps working. Only 127.0.0.1 is ever contacted.
 */
import { afterAll, beforeAll, describe, expect, it } from 'vitest';
import { start, type HfServer } from '../support/hf-server.ts';
import { buildAndServe, foreignRequests, launch, type BuiltApp, type Session } from './support/app-harness.ts';
import { cliPose, goldenImages, maxAbsDiff, type CliPose } from './support/fixtures.ts';

let hf: HfServer;
let app: BuiltApp;
let session: Session;
let cli: CliPose;
let modelBytes: number;

const page = () => session.page;
const WEIGHTS = '/siyan824/reloc3r-224/resolve/main/model.safetensors';

/** Waits until no load is in progress and the model status says `text`; returns the status line. */
async function waitReady(text = ' ready on '): Promise<string> {
  await page().waitForFunction(
    (t) =>
      (document.querySelector('.progress-box') as HTMLElement | null)?.hidden &&
      document.querySelector('[data-testid=model-status]')?.textContent?.includes(t),
    text,
    { timeout: 90_000 },
  );
  return (await page().getByTestId('model-status').textContent()) ?? '';
}

async function runGoldenPair(): Promise<{ T_1from2: number[][]; T_2from1: number[][] }> {
  const p = page();
  await p.getByLabel('Image 1', { exact: true }).setInputFiles(goldenImages.view1);
  await p.getByLabel('Image 2', { exact: true }).setInputFiles(goldenImages.view2);
  await expect.poll(() => p.getByTestId('image-slot-2').textContent()).toContain('view2.png');
  await expect.poll(() => p.getByTestId('image-slot-1').textContent()).toContain('view1.png');
  const before = Number((await p.getByTestId('scene').getAttribute('data-pairs')) ?? '0');
  await p.getByRole('button', { name: 'Run', exact: true }).click();
  await p.waitForFunction(
    (n) => Number(document.querySelector('[data-testid=scene]')?.getAttribute('data-pairs') ?? '0') > n,
    before,
    { timeout: 90_000 },
  );
  return JSON.parse((await p.getByTestId('numbers').getAttribute('data-result')) ?? 'null') as {
    T_1from2: number[][];
    T_2from1: number[][];
  };
}

const gets = (path: string) => hf.requests.filter((r) => r.method === 'GET' && r.path === path);

beforeAll(async () => {
  [hf, app, cli] = await Promise.all([start(), buildAndServe(), cliPose(224)]);
  modelBytes = hf.fileBytes('siyan824/reloc3r-224', 'model.safetensors').byteLength;
  session = await launch();
  await page().goto(app.url);
  await page().waitForSelector('#app[data-ready="true"]');
});

afterAll(async () => {
  await session?.close();
  await app?.close();
  await hf?.close();
});

describe('model download (local Hugging Face stand-in)', () => {
  it('the model server URL is a persisted setting', async () => {
    const p = page();
    await expect.poll(() => p.getByTestId('cache-size').textContent()).toContain('Nothing cached yet');
    await p.getByText('Settings', { exact: true }).click();
    const url = p.getByLabel('Model server URL');
    await url.fill(hf.baseUrl);
    await url.press('Enter');
    await expect
      .poll(() => p.evaluate(() => localStorage.getItem('reloc3r.settings.v1') ?? ''))
      .toContain(`"url":"${hf.baseUrl}"`);
    await p.reload();
    await p.waitForSelector('#app[data-ready="true"]');
    expect(await p.getByLabel('Model server URL').inputValue()).toBe(hf.baseUrl);
    expect(hf.requests).toEqual([]); // nothing is fetched before the user asks for a model
  });

  it('shows progress (bytes, %, speed, ETA) and resumes with a Range request after the connection is cut', async () => {
    const p = page();
    const cutAt = 12_000_000;
    hf.setFaults([{ file: 'model.safetensors', bytesPerSecond: 6_000_000, dropAfterBytes: cutAt, times: 1 }]);
    await p.getByRole('radio', { name: /^Reloc3r-224/ }).check();
    await p.getByRole('button', { name: /^Download Reloc3r-224/ }).click();
    const seen: Array<{ text: string; value: number | null; stage: string }> = [];
    const deadline = Date.now() + 60_000;
    while (Date.now() < deadline) {
      const sample = await p.evaluate(() => {
        const box = document.querySelector('.progress-box') as HTMLElement | null;
        const bar = box?.querySelector('progress') as HTMLProgressElement | null;
        return box && !box.hidden
          ? {
              text: box.querySelector('.progress-text')?.textContent ?? '',
              value: bar && bar.hasAttribute('value') ? bar.value : null,
              stage: box.querySelector('.stage')?.textContent ?? '',
            }
          : null;
      });
      if (!sample) break;
      seen.push(sample);
      await p.waitForTimeout(150);
    }
    const status = await waitReady();
    expect(status).toContain(`Reloc3r-224 ready on WASM`);
    expect(status).toContain('downloaded');

    const mid = seen.filter((s) => s.value !== null && s.value > 0 && s.value < 100);
    expect(mid.length).toBeGreaterThan(3);
    expect(mid.some((s) => /^\d[\d.]* MB of 37\.3 MB \(\d+ %\) · \d[\d.]* [kM]B\/s · ETA \d+ s$/.test(s.text))).toBe(
      true,
    );
    expect(seen.some((s) => s.stage.includes(`(resumed at ${(cutAt / 1e6).toFixed(1)} MB)`))).toBe(true);

    const w = gets(WEIGHTS);
    expect(w).toHaveLength(2);
    expect(w[0]).toMatchObject({ range: null, dropped: true, status: 200 });
    expect(w[1].status).toBe(206);
    expect(w[1].range).toBe(`bytes=${cutAt}-`);
    expect(w[0].bytesSent + w[1].bytesSent).toBe(modelBytes);
    await expect.poll(() => p.getByRole('list', { name: 'Cached models' }).textContent()).toContain('Reloc3r-224');
    hf.setFaults([]);
  });

  it('runs the golden pair on the downloaded model: both heads equal the CLI within 5e-3', async () => {
    const r = await runGoldenPair();
    const d = Math.max(maxAbsDiff(r.T_1from2, cli.T_1from2), maxAbsDiff(r.T_2from1, cli.T_2from1));
    console.info(`[e2e download] app vs CLI, 224: max |diff| over both heads ${d.toExponential(2)}`);
    expect(d).toBeLessThanOrEqual(5e-3);
  });

  it('after a reload the model comes from the cache: it loads by itself with no request to the server', async () => {
    hf.clearRequests();
    await page().reload();
    await page().waitForSelector('#app[data-ready="true"]');
    const status = await waitReady();
    expect(status).toContain('Reloc3r-224 ready on WASM');
    expect(status).toContain('from the cache');
    expect(status).toMatch(/Sessions created in \d+\.\d s · weights read from the OPFS cache through access handles/);
    const r = await runGoldenPair();
    expect(maxAbsDiff(r.T_1from2, cli.T_1from2)).toBeLessThanOrEqual(5e-3);
    expect(hf.requests).toEqual([]);
  });

  it('"Remove" empties the cache; the next load downloads the whole file again', async () => {
    const p = page();
    await p.getByRole('button', { name: 'Remove Reloc3r-224 from the cache' }).click();
    await expect.poll(() => p.getByTestId('cache-size').textContent()).toContain('Nothing cached yet');
    expect(await p.getByRole('button', { name: /^Download Reloc3r-224/ }).count()).toBe(0); // the loaded model offers "Reload"
    hf.clearRequests();
    await p.getByRole('button', { name: 'Reload Reloc3r-224' }).click();
    await waitReady('downloaded 37.3 MB');
    expect(gets(WEIGHTS).map((r) => [r.status, r.range, r.bytesSent])).toEqual([[200, null, modelBytes]]);
  });

  it('a 404 and a non-checkpoint file give clear messages; the loaded model keeps working', async () => {
    const p = page();
    await p.getByRole('radio', { name: /^Reloc3r-512/ }).check();
    hf.setFaults([
      { file: 'model.safetensors', status: 404 },
      { file: 'Reloc3r-512.pth', status: 404 },
    ]);
    await p.getByRole('button', { name: /^Download Reloc3r-512/ }).click();
    const notFound = p.getByRole('alert').filter({ hasText: 'Could not load the model' });
    await expect
      .poll(() => notFound.textContent())
      .toContain(`model.safetensors not found at ${hf.baseUrl}/siyan824/reloc3r-512/resolve/main/model.safetensors`);

    hf.setFaults([{ file: 'model.safetensors', notCheckpoint: 'html' }]);
    await p.getByRole('button', { name: /^Download Reloc3r-512/ }).click();
    await expect
      .poll(() => notFound.textContent())
      .toMatch(/reloc3r-512\/resolve\/main\/model\.safetensors sent an HTML page .*not a checkpoint/);
    hf.setFaults([]);

    expect(await p.getByTestId('model-status').textContent()).toContain('Reloc3r-224 ready on WASM');
    const r = await runGoldenPair();
    expect(maxAbsDiff(r.T_1from2, cli.T_1from2)).toBeLessThanOrEqual(5e-3);
    expect((await p.getByRole('list', { name: 'Cached models' }).textContent()) ?? '').not.toContain('Reloc3r-512');
  });

  it('contacted only 127.0.0.1; console errors are only the network failures the test caused', () => {
    expect(foreignRequests(session.requests)).toEqual([]);
    console.info(`[e2e download] console errors (from the induced faults): ${JSON.stringify(session.consoleErrors)}`);
    const unexpected = session.consoleErrors.filter(
      (e) => !/Failed to load resource: the server responded with a status of 404|net::ERR_/.test(e),
    );
    expect(unexpected).toEqual([]);
  });
});
