# SPDX-FileCopyrightText: 2026 The mcw authors
# SPDX-License-Identifier: Apache-2.0
# mcw batch as a Kubernetes Indexed Job: each pod gets JOB_COMPLETION_INDEX
# (0 .. completions-1) and takes that share of the sorted input list; pass the
# same count with --shard-count. The pod encodes with as many threads as its
# CPU limit (MCW_THREADS, from the downward API). Pods can be retried freely:
# inputs whose verified output exists are skipped.
#
# Exit codes: 65 (some input is permanently bad, listed in the report) fails
# that index at once, without a retry; its other inputs are done, and the
# other indexes go on. 75 (temporary failure: disk full, I/O) retries the
# index, at most backoffLimitPerIndex times. A pod evicted or preempted
# (DisruptionTarget) is retried without counting. backoffLimit is left unset:
# with backoffLimitPerIndex it defaults to unlimited, so one index's failures
# never stop the others (add maxFailedIndexes to stop the Job after so many
# failed indexes).
# Needs Kubernetes 1.29+ (backoffLimitPerIndex and FailIndex, beta in 1.29,
# GA in 1.33). tests/deploy/k8s_job_test.py checks these rules.
#
#   kubectl apply -f service/deploy/k8s-indexed-job.yaml
apiVersion: batch/v1
kind: Job
metadata:
  name: mcw-batch
spec:
  completionMode: Indexed
  completions: 8
  parallelism: 8
  backoffLimitPerIndex: 3
  podFailurePolicy:
    rules:
      - action: Ignore
        onPodConditions: [{type: DisruptionTarget}]
      # 65: some input is permanently bad (listed in the report): no retry.
      - action: FailIndex
        onExitCodes: {containerName: mcw, operator: In, values: [65]}
      # 75: temporary failure (disk full, I/O): retry the index.
      - action: Count
        onExitCodes: {containerName: mcw, operator: In, values: [75]}
  template:
    spec:
      restartPolicy: Never
      containers:
        - name: mcw
          image: registry.example.com/mcw:latest   # an image with build/mcw installed as /usr/local/bin/mcw
          env:
            - name: MCW_THREADS
              valueFrom:
                resourceFieldRef: {containerName: mcw, resource: limits.cpu, divisor: "1"}
          command: ["sh", "-c"]
          args:
            - >-
              exec mcw batch --files-from /data/inputs.txt --out /data/out --kg 0.5
              --shard-count 8 --threads $(MCW_THREADS)
              --report /data/out/report-$(JOB_COMPLETION_INDEX).jsonl
          resources:
            requests: {cpu: "4", memory: 4Gi}
            limits: {cpu: "4", memory: 8Gi}
          volumeMounts:
            - {name: data, mountPath: /data}
      volumes:
        - name: data
          persistentVolumeClaim: {claimName: caches}
