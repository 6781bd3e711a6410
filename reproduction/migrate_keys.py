#!/usr/bin/env python3
"""Renames the analyzers' keys and CSV columns in committed sweep outputs to
the names of docs/glossary.md, without touching a number.

The committed reproductions (reproduction/quick, reproduction/standard) keep
their collect/ outputs but not their logs, so the analyzers cannot be rerun
on them; this rewrites their key names as text (JSON keys, CSV header rows,
the keys shown in REPORT.md tables), so every digit stays as it was written.
Run once from the repository root: python3 reproduction/migrate_keys.py
Running it again changes nothing. The renames are listed in
docs/notes/glossary-renames.md; readers in src/sweep also accept the old keys.
"""
import pathlib
import re

# Old key -> new key, for JSON objects everywhere.
KEYS = {
    "p_coex": "p_ea_pa", "p_coex_err": "p_ea_err_pa",
    "p_coex_model_err": "p_ea_model_err_pa", "p_coex_stat_err": "p_ea_stat_err_pa",
    "linear_p_coex_err": "linear_p_ea_err_pa", "expected_p_coex_err": "expected_p_ea_err_pa",
    "p_coex_pa_before": "p_ea_pa_before", "p_coex_err_pa_before": "p_ea_err_pa_before",
    "linear_p_coex_err_pa_before": "linear_p_ea_err_pa_before",
    "expected_p_coex_err_pa_after": "expected_p_ea_err_pa_after",
    "p_star": "p_star_pa", "p_star_err": "p_star_err_pa",
    "p_gas": "p_gas_pa", "p_gas_err": "p_gas_err_pa",
    "p_liquid": "p_liquid_pa", "p_liquid_err": "p_liquid_err_pa",
    "p_ea": "p_ea_pa", "p_ea_err": "p_ea_err_pa",
    # EOS points (inside `analyze sizes` results)
    "p": "p_pa", "p_err": "p_err_pa", "t": "temperature_j",
    "p_err_seeds": "p_err_seeds_pa", "p_err_blocks": "p_err_blocks_pa",
    # sweep collect
    "p_mean_pa": "p_pa", "temperature_mean_j": "temperature_j",
}
for side in ("gas", "liquid"):
    for suffix in ("", "_err", "_model_err", "_stat_err"):
        KEYS[f"p_spinodal_{side}{suffix}"] = f"p_spinodal_{side}{suffix}_pa"

# Old CSV column -> new, in header rows only.
COLUMNS = {
    "P": "p_pa", "P_err": "p_err_pa", "T": "temperature_j",
    "P_err_seeds": "p_err_seeds_pa", "P_err_blocks": "p_err_blocks_pa",
    "L_d": "l_d", "P_l": "p_l_pa", "P_g": "p_g_pa", "P_eos_l": "p_eos_l_pa", "P_eos_g": "p_eos_g_pa",
    "p_mean_pa": "p_pa", "temperature_mean_j": "temperature_j",
}

KEY_RE = re.compile(r'"(' + "|".join(map(re.escape, sorted(KEYS, key=len, reverse=True))) + r')"(\s*:)')
# In REPORT.md tables: a key as a whole cell word, alone or after a dot (pooled.p_star).
CELL_RE = re.compile(r"(?<=[|. ])(" + "|".join(map(re.escape, sorted(KEYS, key=len, reverse=True))) + r")(?=[ .|])")
ERROR_SOURCE_RE = re.compile(r'("error_source":\s*)"P_err"')


def json_text(text):
    text = KEY_RE.sub(lambda m: f'"{KEYS[m.group(1)]}"{m.group(2)}', text)
    return ERROR_SOURCE_RE.sub(r'\1"p_err_pa"', text)


def csv_text(text):
    head, sep, rest = text.partition("\n")
    cols = [COLUMNS.get(c, c) for c in head.split(",")]
    return ",".join(cols) + sep + rest


def report_text(text):
    out = []
    for line in text.split("\n"):
        if line.startswith("|") and "`" not in line:
            # Single-letter keys (p, t) are too common in prose cells to rename blindly.
            line = CELL_RE.sub(lambda m: KEYS[m.group(1)] if len(m.group(1)) > 1 else m.group(1), line)
            line = line.replace("| error_source | P_err |", "| error_source | p_err_pa |")
        out.append(line)
    return "\n".join(out)


def main():
    for root in ("reproduction/quick", "reproduction/standard"):
        for f in sorted(pathlib.Path(root).rglob("*")):
            if f.suffix == ".json":
                new = json_text(f.read_text())
            elif f.suffix == ".csv":
                new = csv_text(f.read_text())
            elif f.name == "REPORT.md":
                new = report_text(f.read_text())
            else:
                continue
            if new != f.read_text():
                f.write_text(new)
                print("rewrote", f)


if __name__ == "__main__":
    main()
