// Validates server/api/openapi.json with a reader that is not ours (@apidevtools/swagger-parser,
// installed in tests/browser by `npm ci`, see scripts/setup) and checks that every route the C++
// server registers in server/api/api_routes.cpp is documented (and nothing else is).
//
//   node tests/tools/validate_openapi.mjs <openapi.json> [--routes <api_routes.cpp>]
//
// --routes defaults to api_routes.cpp next to the document. Prints
// `openapi: valid (N paths, M operations)` and `routes: ...`; exits 1 on any problem.
import { readFileSync } from "node:fs";
import { createRequire } from "node:module";
import path from "node:path";
import { fileURLToPath } from "node:url";

const here = path.dirname(fileURLToPath(import.meta.url));
const METHODS = ["get", "put", "post", "delete", "options", "head", "patch", "trace"];

function usage(message) {
  console.error(`validate_openapi: ${message}`);
  console.error("usage: node validate_openapi.mjs <openapi.json> [--routes <api_routes.cpp>]");
  process.exit(2);
}

const args = process.argv.slice(2);
let documentPath = null;
let routesPath = null;
for (let i = 0; i < args.length; ++i) {
  if (args[i] === "--routes") {
    if (i + 1 >= args.length) usage("--routes needs a file");
    routesPath = args[++i];
  } else if (args[i].startsWith("-")) {
    usage(`unknown option ${args[i]}`);
  } else if (documentPath === null) {
    documentPath = args[i];
  } else {
    usage(`unexpected argument ${args[i]}`);
  }
}
if (documentPath === null) usage("no document given");
documentPath = path.resolve(documentPath);
routesPath = path.resolve(routesPath ?? path.join(path.dirname(documentPath), "api_routes.cpp"));

// swagger-parser is CommonJS and lives in tests/browser/node_modules. ESM imports ignore NODE_PATH,
// so resolve it with require() anchored at tests/browser (NODE_PATH still works as a fallback).
function loadSwaggerParser() {
  const anchors = [path.join(here, "..", "browser", "package.json"),
                   path.join(process.cwd(), "package.json")];
  for (const anchor of anchors) {
    try {
      return createRequire(anchor)("@apidevtools/swagger-parser");
    } catch (error) {
      if (error.code !== "MODULE_NOT_FOUND") throw error;
    }
  }
  console.error("validate_openapi: @apidevtools/swagger-parser not found; run `npm ci` in " +
                path.join(here, "..", "browser") + " (scripts/setup does)");
  process.exit(2);
}

// One API route regex of httplib -> the concrete paths it serves, `{}` for a path parameter:
// `/api/runs/([^/]+)/(camera|depth)\.png` -> /api/runs/{}/camera.png, /api/runs/{}/depth.png.
// Returns null for a pattern that is not of that form (the catch-all `/api/.*` fallbacks). A lone
// `.` counts as the literal dot it stands for ("/api/openapi.json").
const NOT_LITERAL = /\.[*+?]|[*+?()[\]|^$\\]/;
const literal = (text) => !NOT_LITERAL.test(text.replaceAll("\\.", ""));
function expandRoute(pattern) {
  let forms = [pattern.replaceAll("([^/]+)", "\u0000")];
  const group = /\(([^()]*)\)/;
  for (;;) {
    const next = [];
    let expanded = false;
    for (const form of forms) {
      const match = form.match(group);
      if (!match) {
        next.push(form);
        continue;
      }
      const alternatives = match[1].split("|");
      if (!alternatives.every(literal)) return null;
      expanded = true;
      for (const alt of alternatives) {
        next.push(form.slice(0, match.index) + alt + form.slice(match.index + match[0].length));
      }
    }
    forms = next;
    if (!expanded) break;
  }
  const paths = [];
  for (const form of forms) {
    if (!literal(form)) return null;
    paths.push(form.replaceAll("\\.", ".").replaceAll("\u0000", "{}"));
  }
  return paths;
}

function registeredRoutes(source) {
  const call = /\bserver\.(Get|Post|Put|Patch|Delete)\(\s*(?:R"\(([\s\S]*?)\)"|"((?:[^"\\]|\\.)*)")/g;
  const routes = [];
  const skipped = [];
  for (const match of source.matchAll(call)) {
    const method = match[1].toLowerCase();
    const pattern = match[2] ?? match[3].replace(/\\(.)/g, "$1");
    const paths = expandRoute(pattern);
    if (paths === null) {
      skipped.push(`${method.toUpperCase()} ${pattern}`);
      continue;
    }
    for (const p of paths) routes.push(`${method.toUpperCase()} ${p}`);
  }
  return { routes, skipped };
}

function documentedRoutes(document) {
  const routes = [];
  for (const [p, item] of Object.entries(document.paths ?? {})) {
    for (const method of METHODS) {
      if (item && typeof item === "object" && method in item) {
        routes.push(`${method.toUpperCase()} ${p.replace(/\{[^}]*\}/g, "{}")}`);
      }
    }
  }
  return routes;
}

let failed = false;

// 1. The document against the OpenAPI 3.0 schema and swagger-parser's semantic checks.
const SwaggerParser = loadSwaggerParser();
let text;
try {
  text = readFileSync(documentPath, "utf8");
} catch (error) {
  console.error(`validate_openapi: cannot read ${documentPath}: ${error.message}`);
  process.exit(1);
}
let document = null;
try {
  document = JSON.parse(text);
} catch (error) {
  console.error(`openapi: ${documentPath} is not JSON: ${error.message}`);
  process.exit(1);
}
try {
  // Validate a copy: swagger-parser dereferences the object it gets.
  const api = await SwaggerParser.validate(structuredClone(document));
  const paths = Object.keys(api.paths ?? {});
  const operations = paths.reduce(
      (n, p) => n + METHODS.filter((m) => api.paths[p] && m in api.paths[p]).length, 0);
  console.log(`openapi: valid (${paths.length} paths, ${operations} operations)`);
} catch (error) {
  failed = true;
  console.error(`openapi: ${documentPath} is not a valid OpenAPI ${document.openapi ?? ""} document:`);
  // The message lists every schema error (ajv's, one a line); error.details repeats them.
  console.error(String(error.message).trimEnd().replace(/^/gm, "  "));
}

// 2. Every route of the C++ server documented, and no documented route the server does not serve.
let source;
try {
  source = readFileSync(routesPath, "utf8");
} catch (error) {
  console.error(`routes: cannot read ${routesPath}: ${error.message}`);
  process.exit(1);
}
const { routes: registered, skipped } = registeredRoutes(source);
const documented = documentedRoutes(document);
if (registered.length === 0) {
  failed = true;
  console.error(`routes: found no server.Get/Post/Put/Patch/Delete route in ${routesPath}`);
}
const missing = [...new Set(registered)].filter((r) => !documented.includes(r));
const extra = documented.filter((r) => !registered.includes(r));
if (missing.length > 0) {
  failed = true;
  console.error(`routes: ${missing.length} route(s) of ${path.basename(routesPath)} missing from ` +
                `the document (path parameters shown as {}):`);
  for (const r of missing) console.error(`  ${r}`);
}
if (extra.length > 0) {
  failed = true;
  console.error(`routes: ${extra.length} documented operation(s) the server does not register:`);
  for (const r of extra) console.error(`  ${r}`);
}
if (missing.length === 0 && extra.length === 0 && registered.length > 0) {
  console.log(`routes: all ${new Set(registered).size} routes of ${path.basename(routesPath)} ` +
              `documented` + (skipped.length ? ` (catch-alls not compared: ${skipped.join(", ")})` : ""));
}
process.exit(failed ? 1 : 0);
