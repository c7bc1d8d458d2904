/**
 * Screenshots of the built app taken by the e2e tests. With RELOC3R_SCREENSHOTS=1 (`npm run screenshots`) they are
 * the README's: written to docs/screenshots/. Otherwise they go to a temp folder removed after the test file, so a
 * plain test run leaves the working tree as it was.
 */
import { mkdirSync, mkdtempSync, rmSync } from 'node:fs';
import { tmpdir } from 'node:os';
import { join } from 'node:path';
import type { Locator } from 'playwright-core';
import { afterAll } from 'vitest';
import { repoRoot } from '../../support/paths.ts';

export const README_SCREENSHOT_DIR = join(repoRoot, 'docs', 'screenshots');

/** Whether this run writes the README's screenshots (RELOC3R_SCREENSHOTS=1). */
export function writesReadmeScreenshots(): boolean {
  return process.env.RELOC3R_SCREENSHOTS === '1';
}

let tempDir: string | null = null;

// This module is imported while Vitest collects a test file, so the hook belongs to that file's root suite.
afterAll(() => {
  if (tempDir) rmSync(tempDir, { recursive: true, force: true });
  tempDir = null;
});

/** Where this test file's screenshots go (created on first use). */
export function screenshotDir(): string {
  if (writesReadmeScreenshots()) {
    mkdirSync(README_SCREENSHOT_DIR, { recursive: true });
    return README_SCREENSHOT_DIR;
  }
  tempDir ??= mkdtempSync(join(tmpdir(), 'reloc3r-e2e-screenshots-'));
  return tempDir;
}

/** A masked box is painted in the app's line grey (--line): visibly blanked, without Playwright's default pink. */
export const SCREENSHOT_MASK_COLOR = '#2a2f3a';

/**
 * Screenshot of `target` as `<name>.png` in screenshotDir(); returns the PNG's bytes. It starts from the same page
 * state whatever the test did before: the mouse parked at the page's top-left corner (no hover left on what was
 * last clicked), the page scrolled to its top (a selection scrolls its strip item into view), two frames let
 * through. `runDependent` lists what differs between runs of the same inputs (wall-clock timings): it is painted
 * over in the picture only; the page itself is untouched.
 */
export async function saveScreenshot(target: Locator, name: string, runDependent: Locator[] = []): Promise<Buffer> {
  const page = target.page();
  await page.mouse.move(0, 0);
  await page.evaluate(
    () =>
      new Promise<void>((resolve) => {
        window.scrollTo(0, 0);
        requestAnimationFrame(() => requestAnimationFrame(() => resolve()));
      }),
  );
  return target.screenshot({
    path: join(screenshotDir(), `${name}.png`),
    animations: 'disabled',
    mask: runDependent,
    maskColor: SCREENSHOT_MASK_COLOR,
  });
}
