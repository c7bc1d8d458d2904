/**
 * Messages where the user looks, in the built app: an error raised after Run appears in the status line under
 * Run, announced (aria-live assertive) and focused; a message about one tab is not shown in the other and comes
 * back with its tab.
 */
import sharp from 'sharp';
import { afterAll, beforeAll, describe, expect, it } from 'vitest';
import { buildAndServe, launch, type BuiltApp, type Session } from './support/app-harness.ts';
import { goldenImages, openGoldenCheckpoint } from './support/fixtures.ts';

let app: BuiltApp;
let session: Session;
const page = () => session.page;
const STRIP_MESSAGE = 'strip.png: image is 4000x16; its aspect ratio is too extreme for 512 preprocessing';

beforeAll(async () => {
  app = await buildAndServe();
  session = await launch({ viewport: { width: 1100, height: 700 } });
  await page().goto(app.url);
  await page().waitForSelector('#app[data-ready="true"]');
  await openGoldenCheckpoint(page());
}, 300_000);

afterAll(async () => {
  await session?.close();
  await app?.close();
});

describe('messages', () => {
  it('a run that fails says why in the status line under Run, announced and focused', async () => {
    const p = page();
    const strip = await sharp({ create: { width: 4000, height: 16, channels: 3, background: '#808080' } })
      .png()
      .toBuffer();
    await p.getByLabel('Image 1', { exact: true }).setInputFiles(goldenImages.view1);
    await p
      .getByLabel('Image 2', { exact: true })
      .setInputFiles({ name: 'strip.png', mimeType: 'image/png', buffer: strip });
    await expect.poll(() => p.getByTestId('image-slot-2').textContent()).toContain('strip.png · 4000×16');
    await p.getByRole('radio', { name: '512', exact: true }).check();
    await p.getByRole('button', { name: /^Run( again)?$/ }).click();
    const status = p.getByTestId('run-status');
    await expect.poll(() => status.textContent(), { timeout: 60_000 }).toContain(STRIP_MESSAGE);
    expect(await status.getAttribute('aria-live')).toBe('assertive');
    expect(await status.getAttribute('class')).toContain('error');
    expect(await p.evaluate(() => document.activeElement?.getAttribute('data-testid'))).toBe('run-status');
    expect(await status.isVisible()).toBe(true);
    await expect.poll(() => p.getByRole('alert').filter({ hasText: STRIP_MESSAGE }).isVisible()).toBe(true);
  });

  it("a tab's messages are not shown in the other tab, and come back with their tab", async () => {
    const p = page();
    const pairAlert = p.getByRole('alert').filter({ hasText: STRIP_MESSAGE });
    await p.getByRole('tab', { name: /Video \/ image set/ }).click();
    await p.waitForFunction(() => document.querySelector('#app')?.getAttribute('data-mode') === 'video');
    expect(await pairAlert.isVisible()).toBe(false);
    await p.getByLabel('Video or images', { exact: true }).setInputFiles({
      name: 'notes.txt',
      mimeType: 'text/plain',
      buffer: Buffer.from('not a video\n'.repeat(50)),
    });
    const videoAlert = p.getByRole('alert').filter({ hasText: 'notes.txt' });
    await expect.poll(() => videoAlert.isVisible(), { timeout: 30_000 }).toBe(true);
    await p.getByRole('tab', { name: /Photo pair/ }).click();
    await p.waitForFunction(() => document.querySelector('#app')?.getAttribute('data-mode') === 'pair');
    expect(await videoAlert.isVisible()).toBe(false);
    expect(await pairAlert.isVisible()).toBe(true);
  });
});
