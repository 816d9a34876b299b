// Throughput of independent AVX2 FMA chains on 1 or 2 threads: whether the two vCPUs share
// one core's execution units (they would give ~1x) or are two cores (~2x). Usage: ./fma THREADS
#include <immintrin.h>
#include <pthread.h>
#include <stdio.h>
#include <stdlib.h>
#include <time.h>
static long ITER=400000000L/2;
static double now(){struct timespec t;clock_gettime(CLOCK_MONOTONIC,&t);return t.tv_sec+1e-9*t.tv_nsec;}
static void* work(void* arg){
  __m256d a[10]; for(int k=0;k<10;k++) a[k]=_mm256_set1_pd(1.0+k*1e-9);
  __m256d m=_mm256_set1_pd(0.999999999), c=_mm256_set1_pd(1e-9);
  for(long i=0;i<ITER;i++){ for(int k=0;k<10;k++) a[k]=_mm256_fmadd_pd(a[k],m,c); }
  double s=0; for(int k=0;k<10;k++){double t[4];_mm256_storeu_pd(t,a[k]);s+=t[0];}
  *(double*)arg=s; return 0;
}
int main(int argc,char**argv){
  int n=atoi(argv[1]); pthread_t th[8]; double r[8];
  double t0=now(); for(int i=0;i<n;i++) pthread_create(&th[i],0,work,&r[i]); for(int i=0;i<n;i++) pthread_join(th[i],0);
  double t=now()-t0; printf("%d threads: %.3f s, %.2f GFMA/s total (%g)\n",n,t,n*ITER*10*4/t/1e9,r[0]);
}
