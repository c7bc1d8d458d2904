/**
 * Vitest globalSetup for the browser project: starts the local Hugging Face stand-in (hf-server.ts) in Node and
 * hands its URL to browser tests as `inject('hfServerUrl')`. Browser tests switch faults and read the request log
 * over its /__control endpoints.
 */
import type { TestProject } from 'vitest/node';
import { start } from './hf-server.ts';

declare module 'vitest' {
  export interface ProvidedContext {
    /** Endpoint of the local HF stand-in, e.g. http://127.0.0.1:PORT (files at /<repo>/resolve/main/<file>). */
    hfServerUrl: string;
  }
}

export default async function setup(project: TestProject): Promise<() => Promise<void>> {
  const server = await start();
  project.provide('hfServerUrl', server.baseUrl);
  return () => server.close();
}
