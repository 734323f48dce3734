#!/usr/bin/env python3
# SPDX-FileCopyrightText: 2026 The mcw authors
# SPDX-License-Identifier: Apache-2.0
"""Checks service/deploy/k8s-indexed-job.yaml against what the README says it
does, and against the batch/v1 Job rules that would make the API server
reject it:

  - an Indexed Job whose completions equal mcw batch --shard-count;
  - backoffLimitPerIndex set (FailIndex needs it) and no backoffLimit, so the
    per-index limit is the only one;
  - the pod failure policy, read first match wins as Kubernetes does: exit 65
    fails its index (FailIndex), exit 75 is retried and counted (Count);
  - restartPolicy Never (a pod failure policy needs it);
  - --threads from the container's CPU limit through the downward API.

  tests/deploy/k8s_job_test.py [JOB_YAML]

Exit 0: passed; 1: failed (each broken rule is listed); 77: skipped
(python3-yaml missing).
"""
import os
import re
import sys

try:
    import yaml
except ImportError:
    print("SKIP: python3-yaml not installed")
    sys.exit(77)

HERE = os.path.dirname(os.path.abspath(__file__))
DEFAULT = os.path.join(HERE, "..", "..", "service", "deploy", "k8s-indexed-job.yaml")


def rule_matches(rule, code, container):
    """Whether a podFailurePolicy rule matches a container exiting with code."""
    on = rule.get("onExitCodes")
    if not on:
        return False  # onPodConditions: not about exit codes
    if on.get("containerName") not in (None, container):
        return False
    values = on.get("values") or []
    if on.get("operator") == "In":
        return code in values
    if on.get("operator") == "NotIn":
        return code not in values
    return False


def action_for(rules, code, container):
    for rule in rules:
        if rule_matches(rule, code, container):
            return rule.get("action")
    return None  # no rule: the failure counts against the backoff limits


def check(doc):
    errors = []

    def need(ok, what):
        if not ok:
            errors.append(what)
        return ok

    if not need(isinstance(doc, dict), "the file is not one YAML mapping"):
        return errors
    need(doc.get("apiVersion") == "batch/v1", "apiVersion is not batch/v1")
    need(doc.get("kind") == "Job", "kind is not Job")
    spec = doc.get("spec") or {}
    need(spec.get("completionMode") == "Indexed", "spec.completionMode is not Indexed")
    completions = spec.get("completions")
    need(isinstance(completions, int) and completions >= 1, "spec.completions is not a positive integer")
    parallelism = spec.get("parallelism", 1)
    need(isinstance(parallelism, int) and 1 <= parallelism, "spec.parallelism is not a positive integer")

    per_index = spec.get("backoffLimitPerIndex")
    need(isinstance(per_index, int) and per_index >= 1,
         "spec.backoffLimitPerIndex missing or < 1 (FailIndex needs it; it bounds the retries of exit 75)")
    need("backoffLimit" not in spec,
         "spec.backoffLimit is set: a Job-wide cap on top of backoffLimitPerIndex lets one index's "
         "failures stop all the others")

    pod = (spec.get("template") or {}).get("spec") or {}
    need(pod.get("restartPolicy") == "Never", "template.spec.restartPolicy is not Never")
    containers = pod.get("containers") or []
    mcw = [c for c in containers if c.get("name") == "mcw"]
    if not need(len(mcw) == 1, "no single container named mcw"):
        return errors
    c = mcw[0]

    rules = (spec.get("podFailurePolicy") or {}).get("rules") or []
    need(action_for(rules, 65, "mcw") == "FailIndex",
         f"exit 65 is handled by {action_for(rules, 65, 'mcw')!r}, want FailIndex (no retry of a bad input)")
    need(action_for(rules, 75, "mcw") == "Count",
         f"exit 75 is handled by {action_for(rules, 75, 'mcw')!r}, want Count (retried, per-index backoff)")
    for i, rule in enumerate(rules):
        on = rule.get("onExitCodes")
        if on and on.get("containerName") not in (None, "mcw"):
            errors.append(f"podFailurePolicy rule {i} names container {on.get('containerName')!r}, not mcw")
        if on and on.get("operator") == "In" and 0 in (on.get("values") or []):
            errors.append(f"podFailurePolicy rule {i}: exit code 0 is not allowed with In")

    command = " ".join(str(x) for x in (c.get("command") or []) + (c.get("args") or []))
    need(re.search(r"\bmcw batch\b", command), "the container does not run mcw batch")
    shard = re.search(r"--shard-count[ =](\d+)\b", command)
    if need(shard, "no --shard-count N in the command"):
        need(int(shard.group(1)) == completions,
             f"--shard-count {shard.group(1)} differs from completions {completions}")
    report = re.search(r"--report[ =](\S+)", command)
    need(report and "$(JOB_COMPLETION_INDEX)" in report.group(1),
         "--report FILE does not name the index ($(JOB_COMPLETION_INDEX)): pods would share one report")

    cpu_vars = []
    for e in c.get("env") or []:
        ref = (e.get("valueFrom") or {}).get("resourceFieldRef") or {}
        if ref.get("resource") == "limits.cpu" and ref.get("containerName") in (None, "mcw"):
            cpu_vars.append(e.get("name"))
    if need(cpu_vars, "no env var from resourceFieldRef limits.cpu of container mcw"):
        need(any(re.search(r"--threads[ =]\$\(" + re.escape(v) + r"\)", command) for v in cpu_vars),
             f"--threads is not given $({cpu_vars[0]}) (the CPU limit)")
    limits = (c.get("resources") or {}).get("limits") or {}
    need("cpu" in limits, "container mcw has no CPU limit (limits.cpu would be the node's CPUs)")
    return errors


def main():
    path = sys.argv[1] if len(sys.argv) > 1 else DEFAULT
    with open(path) as f:
        docs = [d for d in yaml.safe_load_all(f) if d is not None]
    if len(docs) != 1:
        print(f"FAIL: {path}: {len(docs)} YAML documents, want one Job")
        return 1
    errors = check(docs[0])
    for e in errors:
        print(f"FAIL: {path}: {e}")
    if errors:
        return 1
    print(f"ok: {path}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
