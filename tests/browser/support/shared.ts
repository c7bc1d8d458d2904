import { inject } from 'vitest';

declare module 'vitest' {
  export interface ProvidedContext {
    /** URL prefix under which the browser can fetch files of ../shared (golden data, data sets). */
    sharedUrl: string;
    /** Absolute path of ../shared on the machine running the tests (for Node-side browser commands). */
    sharedPath: string;
  }
}

/** URL of a file inside ../shared, e.g. sharedUrl('golden/reloc3r-small/config.json'). */
export function sharedUrl(relativePath: string): string {
  return `${inject('sharedUrl')}/${relativePath}`;
}

export async function fetchShared(relativePath: string): Promise<Uint8Array> {
  const response = await fetch(sharedUrl(relativePath));
  if (!response.ok) throw new Error(`fetch ${relativePath}: HTTP ${response.status}`);
  return new Uint8Array(await response.arrayBuffer());
}

/** Absolute server-side path of a file inside ../shared (for browser commands that run in Node). */
export function sharedPath(relativePath: string): string {
  return `${inject('sharedPath')}/${relativePath}`;
}
