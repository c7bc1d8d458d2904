/**
 * Diagnostics for `reloc3r bench footprint --probe`: the size of onnxruntime-web's wasm heap as the worker sees it
 * (memory.buffer.byteLength). ORT keeps its WebAssembly.Memory private, so the constructor is wrapped before ORT
 * loads and every memory made afterwards is remembered; only the bench worker does this, and only when asked.
 */
export interface WasmHeapProbe {
  /** The largest wasm memory made since the probe started, in MiB (0 before ORT made one). */
  heapMb(): number;
}

export function probeWasmMemories(): WasmHeapProbe {
  const memories: WebAssembly.Memory[] = [];
  const holder = WebAssembly as { Memory: typeof WebAssembly.Memory };
  holder.Memory = new Proxy(holder.Memory, {
    construct(target, args: [WebAssembly.MemoryDescriptor]) {
      const memory = new target(...args);
      memories.push(memory);
      return memory;
    },
  });
  return {
    heapMb: () => Math.round(Math.max(0, ...memories.map((m) => m.buffer.byteLength)) / 2 ** 20),
  };
}
