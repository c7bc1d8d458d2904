/**
 * Where the e2e tests' screenshots go: a temp folder outside the repository unless RELOC3R_SCREENSHOTS=1 asks for
 * the README's (docs/screenshots/), so a plain test run leaves the working tree unchanged.
 */
import { existsSync } from 'node:fs';
import { join, relative } from 'node:path';
import type { Locator } from 'playwright-core';
import { afterEach, describe, expect, it, vi } from 'vitest';
import { repoRoot } from '../support/paths.ts';
import { README_SCREENSHOT_DIR, saveScreenshot, screenshotDir } from './support/screenshots.ts';

/** A stand-in for a Playwright locator that records where it was asked to write. */
function recordingLocator(paths: string[]): Locator {
  const screenshot = (options: { path: string }) => {
    paths.push(options.path);
    return Promise.resolve(Buffer.from('png'));
  };
  return { screenshot } as unknown as Locator;
}

afterEach(() => {
  vi.unstubAllEnvs();
});

describe('e2e screenshots', () => {
  it('go to an existing temp folder outside the repository when RELOC3R_SCREENSHOTS is not 1', async () => {
    for (const value of [undefined, '', '0']) {
      vi.stubEnv('RELOC3R_SCREENSHOTS', value);
      const dir = screenshotDir();
      expect(existsSync(dir)).toBe(true);
      expect(relative(repoRoot, dir).startsWith('..')).toBe(true);
      const paths: string[] = [];
      expect((await saveScreenshot(recordingLocator(paths), 'probe')).toString()).toBe('png');
      expect(paths).toEqual([join(dir, 'probe.png')]);
    }
  });

  it('go to docs/screenshots/ (the README) with RELOC3R_SCREENSHOTS=1', async () => {
    vi.stubEnv('RELOC3R_SCREENSHOTS', '1');
    expect(README_SCREENSHOT_DIR).toBe(join(repoRoot, 'docs', 'screenshots'));
    expect(screenshotDir()).toBe(README_SCREENSHOT_DIR);
    const paths: string[] = [];
    await saveScreenshot(recordingLocator(paths), 'map-explainer');
    expect(paths).toEqual([join(repoRoot, 'docs', 'screenshots', 'map-explainer.png')]);
  });
});
