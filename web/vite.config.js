// The page is static files: `npm run build` writes them to dist/, which
// `mecanum web` (or any static server) serves.
import { defineConfig } from "vite";

export default defineConfig({
  base: "./",
  build: { target: "es2022", outDir: "dist", emptyOutDir: true },
  worker: { format: "es" },
});
