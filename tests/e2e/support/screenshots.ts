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

/** Screenshot of `target` as `<name>.png` in screenshotDir(); returns the PNG's bytes. */
export async function saveScreenshot(target: Locator, name: string): Promise<Buffer> {
  return target.screenshot({ path: join(screenshotDir(), `${name}.png`), animations: 'disabled' });
}
