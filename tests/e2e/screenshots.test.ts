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

/** A stand-in for a Playwright locator that records where it was asked to write (and, in `steps`, the order). */
function recordingLocator(paths: string[], steps: string[] = []): Locator {
  const screenshot = (options: { path: string; mask: Locator[]; maskColor: string }) => {
    steps.push(`screenshot with ${options.mask.length} masked, ${options.maskColor}`);
    paths.push(options.path);
    return Promise.resolve(Buffer.from('png'));
  };
  const page = () => ({
    mouse: {
      move: (x: number, y: number) => {
        steps.push(`mouse to (${x}, ${y})`);
        return Promise.resolve();
      },
    },
    evaluate: () => {
      steps.push('scroll to the top, two frames');
      return Promise.resolve();
    },
  });
  return { screenshot, page } as unknown as Locator;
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

  it('park the mouse, start from the top of the page and paint the run-dependent parts over in the line grey', async () => {
    const steps: string[] = [];
    const timing = {} as Locator;
    await saveScreenshot(recordingLocator([], steps), 'probe', [timing, timing]);
    expect(steps).toEqual(['mouse to (0, 0)', 'scroll to the top, two frames', 'screenshot with 2 masked, #2a2f3a']);
  });
});
