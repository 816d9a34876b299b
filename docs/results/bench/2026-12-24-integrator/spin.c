#include <stdio.h>
#include <stdlib.h>
int main(int c,char**v){ long n=atol(v[1]); double x=1.0,y=0.5; for(long i=0;i<n;i++){ x = x*1.0000001+y; y=y*0.9999999+1e-9; } printf("%g\n",x+y); return 0;}
