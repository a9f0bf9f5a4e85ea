# wakey on Kubernetes: a Deployment of replicas behind a Service, on a PostgreSQL and an S3
# bucket that exist already, and an Indexed Job that spreads one batch CSV over 4 pods.
# docs/scale.md says what of this is tested: the replicas' behaviour on a shared PostgreSQL
# and S3, the job takeover, readiness and sharded batches are; this file itself is not run
# by any test.
#
#   kubectl create secret generic wakey \
#     --from-literal=database-url='postgres://wakey:PASSWORD@postgres:5432/wakey' \
#     --from-literal=aws-access-key-id=... --from-literal=aws-secret-access-key=...
#   kubectl apply -f deploy/kubernetes/wakey.yaml
apiVersion: apps/v1
kind: Deployment
metadata:
  name: wakey
spec:
  replicas: 3
  selector:
    matchLabels: { app: wakey }
  template:
    metadata:
      labels: { app: wakey }
    spec:
      # A pod being stopped finishes nothing: its running jobs are taken up by another pod
      # once their lease (--job-lease) expires.
      terminationGracePeriodSeconds: 10
      securityContext: { runAsNonRoot: true, runAsUser: 10001 }
      containers:
        - name: wakey
          image: wakey:latest   # docker build -t wakey . (the repository's Dockerfile)
          args:
            - serve
            - --host=0.0.0.0
            - --port=8080
            - --storage=s3://wakey-uploads/prod
            - --workers=2
            - --job-lease=30
            - --allow-host=wakey.example.org
          env:
            # From the secret, never on the command line (docs/scale.md).
            - name: WAKEY_DATABASE_URL
              valueFrom: { secretKeyRef: { name: wakey, key: database-url } }
            - name: AWS_ACCESS_KEY_ID
              valueFrom: { secretKeyRef: { name: wakey, key: aws-access-key-id } }
            - name: AWS_SECRET_ACCESS_KEY
              valueFrom: { secretKeyRef: { name: wakey, key: aws-secret-access-key } }
            - name: AWS_REGION
              value: eu-west-1
          ports:
            - containerPort: 8080
          # 200 when the database and the store answer, 503 otherwise.
          readinessProbe:
            httpGet: { path: /api/health, port: 8080, httpHeaders: [{ name: Host, value: localhost }] }
            periodSeconds: 5
            timeoutSeconds: 6
          livenessProbe:
            tcpSocket: { port: 8080 }
            periodSeconds: 10
          resources:
            requests: { cpu: "2", memory: 1Gi }
            limits: { memory: 2Gi }
---
apiVersion: v1
kind: Service
metadata:
  name: wakey
spec:
  selector: { app: wakey }
  ports:
    - port: 80
      targetPort: 8080
---
# One CSV over 4 pods: pod i runs rows i, i+4, …; outputs and resume state go to the bucket,
# so a pod that fails and is retried skips what it finished. The CSV and its GIFs come from
# a volume (here a PersistentVolumeClaim named batch-input, mounted read-only).
apiVersion: batch/v1
kind: Job
metadata:
  name: wakey-batch
spec:
  completionMode: Indexed
  completions: 4
  parallelism: 4
  backoffLimitPerIndex: 3
  template:
    spec:
      restartPolicy: Never
      securityContext: { runAsNonRoot: true, runAsUser: 10001 }
      containers:
        - name: batch
          image: wakey:latest
          command: ["sh", "-c", "exec wakey batch /input/jobs.csv --shard \"$JOB_COMPLETION_INDEX/4\" --storage s3://wakey-renders/run-1"]
          env:
            - name: AWS_ACCESS_KEY_ID
              valueFrom: { secretKeyRef: { name: wakey, key: aws-access-key-id } }
            - name: AWS_SECRET_ACCESS_KEY
              valueFrom: { secretKeyRef: { name: wakey, key: aws-secret-access-key } }
            - name: AWS_REGION
              value: eu-west-1
          volumeMounts:
            - { name: input, mountPath: /input, readOnly: true }
      volumes:
        - name: input
          persistentVolumeClaim: { claimName: batch-input, readOnly: true }
