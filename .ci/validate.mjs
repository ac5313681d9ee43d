#!/usr/bin/env node
// Validates glTF 2.0 files (.glb / .gltf) with the Khronos glTF-Validator.
//
// Usage: node .ci/validate.mjs FILE...   (after `npm install --prefix .ci`)
//
// A .gltf's external resources (its .bin) are really loaded, relative to the file and URI-decoded, so the
// buffer data is checked too. Prints one line per file with its error/warning/info/hint counts, then the
// messages of any error or warning. Exits 1 if any file has an error or a warning (or cannot be read or
// validated), 2 on bad usage, 0 otherwise.

import { readFile } from "node:fs/promises";
import path from "node:path";
import validator from "gltf-validator";

const SEVERITY = ["error", "warning", "info", "hint"];
const MAX_PRINTED = 20;

async function validate(file) {
  const bytes = new Uint8Array(await readFile(file));
  const dir = path.dirname(path.resolve(file));
  const report = await validator.validateBytes(bytes, {
    uri: path.basename(file),
    maxIssues: 0, // unlimited: count everything
    writeTimestamp: false,
    externalResourceFunction: async (uri) => {
      const target = path.resolve(dir, decodeURIComponent(uri));
      try {
        return new Uint8Array(await readFile(target));
      } catch (e) {
        throw `cannot load external resource ${uri} (${target}): ${e.message}`;
      }
    },
  });
  return report;
}

const files = process.argv.slice(2);
if (files.length === 0) {
  console.error("usage: node .ci/validate.mjs FILE.glb|FILE.gltf...");
  process.exit(2);
}

console.log(`glTF-Validator ${validator.version()}`);
let failed = 0;
for (const file of files) {
  let report;
  try {
    report = await validate(file);
  } catch (e) {
    console.log(`FAIL ${file}: validator could not run: ${e}`);
    failed++;
    continue;
  }
  const i = report.issues;
  const bad = i.numErrors > 0 || i.numWarnings > 0;
  const resources = (report.info && report.info.resources) || [];
  const loaded = resources.filter((r) => r.storage === "external").length;
  const extra = loaded > 0 ? `, ${loaded} external resource(s)` : "";
  const minor = [...new Set(i.messages.filter((m) => m.severity >= 2).map((m) => m.code))];
  const codes = minor.length > 0 ? ` (${minor.join(", ")})` : "";
  console.log(
    `${bad ? "FAIL" : "ok  "} ${file}: ${i.numErrors} errors, ${i.numWarnings} warnings, ` +
      `${i.numInfos} infos, ${i.numHints} hints${codes}${extra}`,
  );
  const serious = i.messages.filter((m) => m.severity <= 1);
  for (const m of serious.slice(0, MAX_PRINTED)) {
    console.log(`    ${SEVERITY[m.severity]} ${m.code} at ${m.pointer ?? "?"}: ${m.message}`);
  }
  if (serious.length > MAX_PRINTED) {
    console.log(`    ... and ${serious.length - MAX_PRINTED} more`);
  }
  if (bad) failed++;
}
console.log(`validate: ${files.length - failed} passed, ${failed} failed`);
process.exit(failed > 0 ? 1 : 0);
