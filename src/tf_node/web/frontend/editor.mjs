// The editor's pieces, bundled by esbuild into static/vendor/editor.js (one ES module, no CDN).
// app.js imports only from this bundle, so one version of @codemirror/state is in the page
// (two copies break CodeMirror's instanceof checks).
export { EditorView, basicSetup } from "codemirror";
export { EditorState, Compartment } from "@codemirror/state";
export { keymap } from "@codemirror/view";
export { indentUnit } from "@codemirror/language";
export { python } from "@codemirror/lang-python";
export { setDiagnostics, lintGutter, forEachDiagnostic } from "@codemirror/lint";
