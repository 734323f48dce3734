# SPDX-FileCopyrightText: 2026 The mcw authors
# SPDX-License-Identifier: Apache-2.0
# mcw batch as a Kubernetes Indexed Job: each pod gets JOB_COMPLETION_INDEX
# (0 .. completions-1) and takes that share of the sorted input list; pass the
# same count with --shard-count. Pods can be retried freely: inputs whose
# verified output exists are skipped.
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
  backoffLimit: 16
  podFailurePolicy:
    rules:
      # 65: some input is permanently bad (listed in the report): do not retry.
      - action: Ignore
        onExitCodes: {operator: In, values: [65]}
      # 75: temporary failure (disk full, I/O): retry the pod.
      - action: Count
        onExitCodes: {operator: In, values: [75]}
  template:
    spec:
      restartPolicy: Never
      containers:
        - name: mcw
          image: registry.example.com/mcw:latest   # an image with build/mcw installed as /usr/local/bin/mcw
          command: ["sh", "-c"]
          args:
            - >-
              mcw batch --files-from /data/inputs.txt --out /data/out --kg 0.5
              --shard-count 8 --report /data/out/report-$(JOB_COMPLETION_INDEX).jsonl
          resources:
            requests: {cpu: "4", memory: 4Gi}
            limits: {cpu: "4", memory: 8Gi}
          volumeMounts:
            - {name: data, mountPath: /data}
      volumes:
        - name: data
          persistentVolumeClaim: {claimName: caches}
