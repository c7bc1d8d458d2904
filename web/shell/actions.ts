/** What the shared views (model card, messages) may ask the shell to do (implemented in controller.ts). */
import type { ModelId } from '../../src/weights/catalog.ts';
import type { Settings } from './settings.ts';

export interface ShellActions {
  updateSettings(patch: Partial<Settings>): void;
  /** Download (or load from the cache) the chosen catalog model. */
  loadCatalogModel(model: ModelId): void;
  /** Open a local checkpoint: model.safetensors or a .pth, plus an optional config.json. */
  openLocalCheckpoint(files: File[]): void;
  cancelModelLoad(): void;
  removeCached(model: string): void;
  refreshCache(): void;
  /** Deletes one database token cache entry, or all of them without an id. */
  removeTokenCache(id?: string): void;
  refreshTokenCaches(): void;
  dismissMessage(id: number): void;
}
