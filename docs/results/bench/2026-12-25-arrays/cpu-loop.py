import time
t=time.time(); s=0
for i in range(15_000_000): s+=i*i
print(round(time.time()-t,3))
