/* The world's step called from Python with one C call (wlcli/world/fast.py says why).
 *
 * Stepper(address, table, actions, result, fallback, ranges, threads, keep, ndarray, int64) holds
 * a compiled step function (fast.step_c: int64 step(void *table, int64 lo, int64 hi)), the table
 * of the batch's buffers, the batch's own actions buffer, the object a step returns, the Python
 * function to hand anything else to, the world ranges (lo, hi) that `threads` threads step side by
 * side, and `keep`, the buffers the table points into (held for as long as the stepper lives). It
 * is internal: fast.stepper builds it, and checks what C does not (the table's layout, dtypes).
 *
 * stepper.step(actions) takes an int64 numpy array of shape [B] with a plain stride, copies it
 * into the batch's buffer, checks that every action lies in 0..8 and steps every world; anything
 * else (another type, dtype, shape or stride, or an action out of range) it passes untouched to
 * fallback(actions) and returns what that returns (HouseBatch's own step, which takes lists and
 * other dtypes and says what is wrong). stepper.run() steps on the batch's buffer as it is and
 * returns the step function's result (-1, or the first world whose action is bad).
 *
 * With more than one thread, thread t steps ranges t, t + threads, ... : thread 0 is the caller
 * (the GIL released), the others worker threads of the stepper's own, started at the first step
 * and kept:
 * after a step a worker spins for SPIN_NS waiting for the next one (a step call each from Python
 * comes back within microseconds), then sleeps on a condition variable; the calling thread waits
 * for the workers the same way. A thread pool executor's handoff costs tens of microseconds a
 * step (docs/engine.md). After a fork the workers are gone; the child starts its own.
 *
 * The fallback reaches the batch through a weak reference (fast.py), so a batch and its stepper
 * make no cycle and go the moment the batch does; the type takes part in the garbage collector all
 * the same. No numpy headers: an array's fields are read through the head of numpy's
 * PyArrayObject (numpy/ndarraytypes.h, PyArrayObject_fields; the same layout in numpy 1.x and
 * 2.x), and fast.py checks on every new Stepper that what C reads (`probe`) is what numpy reports.
 */
#define PY_SSIZE_T_CLEAN
#include <Python.h>
#include <pthread.h>
#include <stdatomic.h>
#include <stdint.h>
#include <string.h>
#include <time.h>
#include <unistd.h>

typedef struct {
    PyObject_HEAD
    char *data;
    int nd;
    Py_ssize_t *dimensions;
    Py_ssize_t *strides;
    PyObject *base;
    PyObject *descr;
    int flags;
} ArrayHead;

typedef int64_t (*step_fn)(void *table, int64_t lo, int64_t hi);

#define N_ACTIONS 9
#define RELEASE_GIL_FROM 16 /* worlds: below this a step is too short to be worth the GIL's handoff */
#define MAX_RANGES 4096
#define MAX_THREADS 256
#define SPIN_NS 100000 /* a thread spins this long waiting for the other side before it sleeps */

#if defined(__x86_64__) || defined(__i386__)
#include <immintrin.h>
#define CPU_RELAX() _mm_pause()
#elif defined(__aarch64__)
#define CPU_RELAX() __asm__ __volatile__("yield")
#else
#define CPU_RELAX() ((void)0)
#endif

typedef struct Workers Workers;

typedef struct {
    Workers *pool;
    int index;  /* its thread: 1..n_threads-1 */
    long seen0; /* the step count when it was started: the step it is started for is the next */
} WorkerArg;

struct Workers {
    int n_ranges;
    int n_threads;
    step_fn fn;
    void *table;
    int64_t lo[MAX_RANGES], hi[MAX_RANGES], result[MAX_RANGES];
    pthread_t threads[MAX_THREADS];
    WorkerArg args[MAX_THREADS];
    int started; /* threads started */
    pid_t pid;   /* the process that started them */
    atomic_long generation; /* bumped once a step; a worker steps when it moves */
    atomic_int done;        /* workers through with the current step */
    atomic_int sleepers;     /* workers asleep on `wake` */
    atomic_int main_waiting; /* the calling thread asleep on `finished` */
    atomic_int stop;
    pthread_mutex_t lock;
    pthread_cond_t wake;
    pthread_cond_t finished;
};

typedef struct {
    PyObject_HEAD
    step_fn fn;
    void *table;
    int64_t *actions;
    Py_ssize_t batch;
    Workers *pool; /* NULL for one thread */
    PyObject *table_obj;
    PyObject *keep;
    PyObject *actions_obj;
    PyObject *result;
    PyObject *fallback;
    PyObject *array_type;
    PyObject *dtype;
} Stepper;

static int64_t now_ns(void) {
    struct timespec t;
    clock_gettime(CLOCK_MONOTONIC, &t);
    return (int64_t)t.tv_sec * 1000000000 + t.tv_nsec;
}

static void *worker_main(void *p) {
    WorkerArg *arg = (WorkerArg *)p;
    Workers *w = arg->pool;
    long seen = arg->seen0;
    for (;;) {
        int64_t until = now_ns() + SPIN_NS;
        int spins = 0;
        while (atomic_load(&w->generation) == seen && !atomic_load(&w->stop)) {
            CPU_RELAX();
            if (++spins % 256 == 0 && now_ns() > until) {
                pthread_mutex_lock(&w->lock);
                atomic_fetch_add(&w->sleepers, 1);
                while (atomic_load(&w->generation) == seen && !atomic_load(&w->stop))
                    pthread_cond_wait(&w->wake, &w->lock);
                atomic_fetch_sub(&w->sleepers, 1);
                pthread_mutex_unlock(&w->lock);
            }
        }
        if (atomic_load(&w->stop))
            return NULL;
        seen = atomic_load(&w->generation);
        for (int r = arg->index; r < w->n_ranges; r += w->n_threads)
            w->result[r] = w->fn(w->table, w->lo[r], w->hi[r]);
        atomic_fetch_add(&w->done, 1);
        if (atomic_load(&w->main_waiting)) {
            pthread_mutex_lock(&w->lock);
            pthread_cond_broadcast(&w->finished);
            pthread_mutex_unlock(&w->lock);
        }
    }
}

static int workers_start(Workers *w) {
    atomic_store(&w->stop, 0);
    atomic_store(&w->sleepers, 0);
    atomic_store(&w->done, 0);
    atomic_store(&w->main_waiting, 0);
    pthread_mutex_init(&w->lock, NULL);
    pthread_cond_init(&w->wake, NULL);
    pthread_cond_init(&w->finished, NULL);
    w->pid = getpid();
    for (int i = 1; i < w->n_threads; i++) {
        w->args[i].pool = w;
        w->args[i].index = i;
        w->args[i].seen0 = atomic_load(&w->generation);
        if (pthread_create(&w->threads[i], NULL, worker_main, &w->args[i]) != 0) {
            atomic_store(&w->stop, 1); /* stop the ones started */
            pthread_mutex_lock(&w->lock);
            pthread_cond_broadcast(&w->wake);
            pthread_mutex_unlock(&w->lock);
            for (int j = 1; j < i; j++)
                pthread_join(w->threads[j], NULL);
            return -1;
        }
    }
    w->started = 1;
    return 0;
}

static void workers_stop(Workers *w) {
    if (!w->started)
        return;
    w->started = 0;
    if (w->pid != getpid()) /* a forked child: its copy of the pool has no threads */
        return;
    atomic_store(&w->stop, 1);
    pthread_mutex_lock(&w->lock);
    pthread_cond_broadcast(&w->wake);
    pthread_mutex_unlock(&w->lock);
    for (int i = 1; i < w->n_threads; i++)
        pthread_join(w->threads[i], NULL);
}

/* Step every range; called without the GIL. Returns the first range's non-negative result, or -1;
 * -2 when the workers could not be started. */
static int64_t workers_step(Workers *w) {
    if (w->started && w->pid != getpid())
        w->started = 0; /* forked: start afresh (the parent's threads are not here) */
    if (!w->started && workers_start(w) != 0)
        return -2;
    atomic_store(&w->done, 0);
    atomic_fetch_add(&w->generation, 1);
    if (atomic_load(&w->sleepers) > 0) {
        pthread_mutex_lock(&w->lock);
        pthread_cond_broadcast(&w->wake);
        pthread_mutex_unlock(&w->lock);
    }
    for (int r = 0; r < w->n_ranges; r += w->n_threads)
        w->result[r] = w->fn(w->table, w->lo[r], w->hi[r]);
    int64_t until = now_ns() + SPIN_NS;
    int spins = 0;
    while (atomic_load(&w->done) < w->n_threads - 1) {
        CPU_RELAX();
        if (++spins % 256 == 0 && now_ns() > until) { /* a loaded machine: sleep until the last one is done */
            pthread_mutex_lock(&w->lock);
            atomic_store(&w->main_waiting, 1);
            while (atomic_load(&w->done) < w->n_threads - 1)
                pthread_cond_wait(&w->finished, &w->lock);
            atomic_store(&w->main_waiting, 0);
            pthread_mutex_unlock(&w->lock);
        }
    }
    for (int i = 0; i < w->n_ranges; i++)
        if (w->result[i] >= 0)
            return w->result[i];
    return -1;
}

static int is_plain(Stepper *self, PyObject *obj, Py_ssize_t n) {
    ArrayHead *a = (ArrayHead *)obj;
    return (PyObject *)Py_TYPE(obj) == self->array_type && a->descr == self->dtype && a->nd == 1 &&
           a->dimensions[0] == n && (n == 1 || a->strides[0] == (Py_ssize_t)sizeof(int64_t)) &&
           ((uintptr_t)a->data % sizeof(int64_t)) == 0;
}

static int64_t call_step(Stepper *self) {
    int64_t bad;
    if (self->pool != NULL) {
        Py_BEGIN_ALLOW_THREADS
        bad = workers_step(self->pool);
        Py_END_ALLOW_THREADS
        if (bad == -2)
            PyErr_SetString(PyExc_RuntimeError, "Stepper: could not start its worker threads");
    } else if (self->batch >= RELEASE_GIL_FROM) {
        Py_BEGIN_ALLOW_THREADS
        bad = self->fn(self->table, 0, self->batch);
        Py_END_ALLOW_THREADS
    } else {
        bad = self->fn(self->table, 0, self->batch);
    }
    return bad;
}

static void stepper_drop_pool(Stepper *self) {
    if (self->pool != NULL) {
        Workers *w = self->pool;
        self->pool = NULL;
        Py_BEGIN_ALLOW_THREADS
        workers_stop(w);
        Py_END_ALLOW_THREADS
        PyMem_RawFree(w);
    }
}

static int Stepper_init(Stepper *self, PyObject *args, PyObject *kwds) {
    unsigned long long address;
    PyObject *table, *actions, *result, *fallback, *ranges, *keep, *array_type, *dtype;
    int threads;
    (void)kwds;
    if (self->fn != NULL) {
        PyErr_SetString(PyExc_TypeError, "Stepper: already initialised");
        return -1;
    }
    if (!PyArg_ParseTuple(args, "KOOOOOiOOO", &address, &table, &actions, &result, &fallback, &ranges, &threads,
                          &keep, &array_type, &dtype))
        return -1;
    if (address == 0) {
        PyErr_SetString(PyExc_ValueError, "Stepper: no step function (address 0)");
        return -1;
    }
    if (!PyCallable_Check(fallback)) {
        PyErr_SetString(PyExc_TypeError, "Stepper: fallback must be callable");
        return -1;
    }
    if ((PyObject *)Py_TYPE(table) != array_type || (PyObject *)Py_TYPE(actions) != array_type) {
        PyErr_SetString(PyExc_TypeError, "Stepper: table and actions must be numpy arrays");
        return -1;
    }
    ArrayHead *t = (ArrayHead *)table, *a = (ArrayHead *)actions;
    if (t->nd != 1 || t->strides[0] != (Py_ssize_t)sizeof(int64_t) || a->nd != 1 || a->descr != dtype ||
        (a->dimensions[0] > 1 && a->strides[0] != (Py_ssize_t)sizeof(int64_t)) || a->dimensions[0] < 1) {
        PyErr_SetString(PyExc_TypeError, "Stepper: table and actions must be flat int64 arrays, actions not empty");
        return -1;
    }
    Py_ssize_t batch = a->dimensions[0];
    PyObject *seq = PySequence_Fast(ranges, "Stepper: ranges must be a sequence of (lo, hi) pairs");
    if (seq == NULL)
        return -1;
    Py_ssize_t n = PySequence_Fast_GET_SIZE(seq);
    if (n < 1 || n > MAX_RANGES) {
        Py_DECREF(seq);
        PyErr_Format(PyExc_ValueError, "Stepper: %zd ranges; allowed is 1 to %d", n, MAX_RANGES);
        return -1;
    }
    if (threads < 1) {
        Py_DECREF(seq);
        PyErr_SetString(PyExc_ValueError, "Stepper: threads must be at least 1");
        return -1;
    }
    if (threads > n)
        threads = (int)n;
    if (threads > MAX_THREADS)
        threads = MAX_THREADS;
    Workers *pool = NULL;
    if (threads > 1) {
        pool = PyMem_RawCalloc(1, sizeof(Workers));
        if (pool == NULL) {
            Py_DECREF(seq);
            PyErr_NoMemory();
            return -1;
        }
        pool->n_ranges = (int)n;
        pool->n_threads = threads;
    }
    int64_t next = 0;
    for (Py_ssize_t i = 0; i < n; i++) {
        long long lo, hi;
        if (!PyArg_ParseTuple(PySequence_Fast_GET_ITEM(seq, i), "LL", &lo, &hi) || lo != next || hi <= lo) {
            if (!PyErr_Occurred())
                PyErr_SetString(PyExc_ValueError, "Stepper: ranges must cover 0..B-1 in order, none empty");
            Py_DECREF(seq);
            PyMem_RawFree(pool);
            return -1;
        }
        next = hi;
        if (pool != NULL) {
            pool->lo[i] = lo;
            pool->hi[i] = hi;
        }
    }
    Py_DECREF(seq);
    if (next != batch) {
        PyErr_SetString(PyExc_ValueError, "Stepper: ranges must cover 0..B-1 in order, none empty");
        PyMem_RawFree(pool);
        return -1;
    }
    Py_XSETREF(self->table_obj, Py_NewRef(table));
    Py_XSETREF(self->keep, Py_NewRef(keep));
    Py_XSETREF(self->actions_obj, Py_NewRef(actions));
    Py_XSETREF(self->result, Py_NewRef(result));
    Py_XSETREF(self->fallback, Py_NewRef(fallback));
    Py_XSETREF(self->array_type, Py_NewRef(array_type));
    Py_XSETREF(self->dtype, Py_NewRef(dtype));
    self->fn = (step_fn)(uintptr_t)address;
    self->table = t->data;
    self->actions = (int64_t *)a->data;
    self->batch = batch;
    if (pool != NULL) {
        pool->fn = self->fn;
        pool->table = self->table;
    }
    self->pool = pool;
    return 0;
}

static int Stepper_traverse(Stepper *self, visitproc visit, void *arg) {
    Py_VISIT(self->table_obj);
    Py_VISIT(self->keep);
    Py_VISIT(self->actions_obj);
    Py_VISIT(self->result);
    Py_VISIT(self->fallback);
    Py_VISIT(self->array_type);
    Py_VISIT(self->dtype);
    return 0;
}

static int Stepper_clear(Stepper *self) {
    self->fn = NULL; /* the buffers may go: step nothing after this */
    stepper_drop_pool(self);
    Py_CLEAR(self->table_obj);
    Py_CLEAR(self->keep);
    Py_CLEAR(self->actions_obj);
    Py_CLEAR(self->result);
    Py_CLEAR(self->fallback);
    Py_CLEAR(self->array_type);
    Py_CLEAR(self->dtype);
    return 0;
}

static void Stepper_dealloc(Stepper *self) {
    PyObject_GC_UnTrack(self);
    Stepper_clear(self);
    Py_TYPE(self)->tp_free((PyObject *)self);
}

static PyObject *Stepper_step(Stepper *self, PyObject *actions) {
    if (self->fn == NULL) {
        PyErr_SetString(PyExc_RuntimeError, "Stepper: not initialised");
        return NULL;
    }
    if (!is_plain(self, actions, self->batch))
        return PyObject_CallOneArg(self->fallback, actions);
    const int64_t *given = (const int64_t *)((ArrayHead *)actions)->data;
    for (Py_ssize_t b = 0; b < self->batch; b++)
        if ((uint64_t)given[b] >= N_ACTIONS) /* negative ones wrap above 8 */
            return PyObject_CallOneArg(self->fallback, actions);
    if (given != self->actions)
        memcpy(self->actions, given, (size_t)self->batch * sizeof(int64_t));
    int64_t bad = call_step(self);
    if (bad == -2) { /* no worker threads: the fallback steps instead */
        PyErr_Clear();
        return PyObject_CallOneArg(self->fallback, actions);
    }
    if (bad >= 0) { /* the step refuses no action that passed the check: the compiled step failed */
        PyErr_SetString(PyExc_RuntimeError,
                        "Stepper: the compiled step failed (numba prints its error above, as unraisable)");
        return NULL;
    }
    Py_INCREF(self->result);
    return self->result;
}

static PyObject *Stepper_run(Stepper *self, PyObject *unused) {
    (void)unused;
    if (self->fn == NULL) {
        PyErr_SetString(PyExc_RuntimeError, "Stepper: not initialised");
        return NULL;
    }
    if (self->pool != NULL) { /* the workers do not check first: check, so that none steps */
        for (Py_ssize_t b = 0; b < self->batch; b++)
            if ((uint64_t)self->actions[b] >= N_ACTIONS)
                return PyLong_FromSsize_t(b);
    }
    int64_t bad = call_step(self);
    if (bad == -2)
        return NULL;
    return PyLong_FromLongLong(bad);
}

static PyObject *Stepper_probe(Stepper *self, PyObject *obj) {
    /* What is_plain reads of an array: (data address, nd, first dimension, first stride, descr). */
    ArrayHead *a = (ArrayHead *)obj;
    if (self->fn == NULL || (PyObject *)Py_TYPE(obj) != self->array_type || a->nd < 1) {
        PyErr_SetString(PyExc_TypeError, "probe: a numpy array of at least one dimension, on an initialised Stepper");
        return NULL;
    }
    return Py_BuildValue("(KinnO)", (unsigned long long)(uintptr_t)a->data, a->nd, a->dimensions[0], a->strides[0],
                         a->descr);
}

static PyObject *Stepper_threads(Stepper *self, void *closure) {
    (void)closure;
    return PyLong_FromLong(self->pool == NULL ? 1 : self->pool->n_threads);
}

static PyMethodDef Stepper_methods[] = {
    {"step", (PyCFunction)Stepper_step, METH_O,
     "step(actions): step every world once; actions [B] ints in 0..8 (others go to the fallback)."},
    {"run", (PyCFunction)Stepper_run, METH_NOARGS, "run(): step on the batch's own actions buffer."},
    {"probe", (PyCFunction)Stepper_probe, METH_O,
     "probe(array): (address, nd, shape[0], strides[0], dtype) as C reads them."},
    {NULL, NULL, 0, NULL},
};

static PyGetSetDef Stepper_getset[] = {
    {"threads", (getter)Stepper_threads, NULL, "Threads that step the batch (its ranges).", NULL},
    {NULL, NULL, NULL, NULL, NULL},
};

static PyTypeObject StepperType = {
    PyVarObject_HEAD_INIT(NULL, 0).tp_name = "wlcli.world._stepper.Stepper",
    .tp_basicsize = sizeof(Stepper),
    .tp_flags = Py_TPFLAGS_DEFAULT | Py_TPFLAGS_HAVE_GC,
    .tp_doc = "Stepper(address, table, actions, result, fallback, ranges, threads, keep, ndarray, int64): the step "
              "behind one C call (internal: fast.stepper builds it).",
    .tp_new = PyType_GenericNew,
    .tp_init = (initproc)Stepper_init,
    .tp_dealloc = (destructor)Stepper_dealloc,
    .tp_traverse = (traverseproc)Stepper_traverse,
    .tp_clear = (inquiry)Stepper_clear,
    .tp_free = PyObject_GC_Del,
    .tp_methods = Stepper_methods,
    .tp_getset = Stepper_getset,
};

static struct PyModuleDef module_def = {
    PyModuleDef_HEAD_INIT, "_stepper", "The world's step behind one C call (wlcli/world/fast.py).", -1, NULL,
    NULL, NULL, NULL, NULL};

PyMODINIT_FUNC PyInit__stepper(void) {
    if (PyType_Ready(&StepperType) < 0)
        return NULL;
    PyObject *m = PyModule_Create(&module_def);
    if (m == NULL)
        return NULL;
    Py_INCREF(&StepperType);
    if (PyModule_AddObject(m, "Stepper", (PyObject *)&StepperType) < 0) {
        Py_DECREF(&StepperType);
        Py_DECREF(m);
        return NULL;
    }
    return m;
}
